// Model files through Assimp: glTF 2.0 (.gltf, .glb), COLLADA, FBX, 3DS and every other
// format Assimp reads except OBJ, PLY, STL and OFF, which load_mesh reads (the design's
// OpenMesh readers, scene/mesh_io.hpp). This runs in the importer process
// (scene/importer/main.cpp; scene/asset_importer.cpp starts it).
//
// Post-processing is kept to what the engine needs, so that every triangle of the file
// survives as the file has it: Triangulate (polygons to triangles), SortByPType (points and
// lines split off, then dropped with a warning) and ValidateDataStructure (indices in
// range). Vertices are not joined, degenerate triangles are not removed, meshes are not
// merged. Each aiMesh becomes one Mesh with its one material; each node that refers to a
// mesh becomes one FileNode per mesh, with the node's world transform.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/asset_detail.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/mesh_io_detail.hpp"
#include "sensorcl/engine/base/image_io.hpp"

namespace sensorcl::asset_io {

namespace {

namespace fs = std::filesystem;

std::string lower_extension(const fs::path& file) { return mesh_io::lower(file.extension().string()); }

Eigen::Affine3d to_eigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d e;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) e(r, c) = m[r][c];
  Eigen::Affine3d a;
  a.matrix() = e;
  return a;
}

Eigen::Vector3f linear_rgb(const aiColor4D& c) {
  const Eigen::Vector3f v(c.r, c.g, c.b);
  if (!v.allFinite()) return Eigen::Vector3f::Constant(0.7f);
  return v.cwiseMax(0.0f).cwiseMin(1.0f);
}

// A texture of the file, embedded ("*0", or a name the file embeds) or beside it. Decoded
// once per file; a missing file or one in another format than PNG or JPEG is a warning and
// nullptr, a corrupt PNG or JPEG an Error.
class TextureCache {
public:
  TextureCache(const aiScene& scene, const fs::path& file) : scene_(scene), file_(file) {}

  std::shared_ptr<const Texture> get(const std::string& name) {
    auto [it, added] = cache_.try_emplace(name);
    if (added) it->second = decode(name);
    return it->second;
  }

private:
  std::shared_ptr<const Texture> decode(const std::string& name) {
    const std::string where = file_.string() + ", texture " + name;
    if (const aiTexture* t = scene_.GetEmbeddedTexture(name.c_str())) {
      if (t->mHeight == 0 && !png_or_jpeg({reinterpret_cast<const char*>(t->pcData), t->mWidth}))
        return unsupported(name);
      return embedded(*t, where);
    }
    const fs::path path = file_.parent_path() / fs::path(name);
    if (!fs::is_regular_file(path)) {
      log_warning(file_.string(), ": texture ", name, " not found (", path.string(), "); its material keeps its colour");
      return nullptr;
    }
    if (!mesh_io::png_or_jpeg_file(path)) return unsupported(name);
    return std::make_shared<const Texture>(load_texture(path));
  }

  std::shared_ptr<const Texture> unsupported(const std::string& name) const {
    log_warning(file_.string(), ": texture ", name,
                " is neither PNG nor JPEG (the formats SensorCL decodes); its material keeps its colour");
    return nullptr;
  }

  static std::shared_ptr<const Texture> embedded(const aiTexture& t, const std::string& where) {
    if (t.mHeight == 0) {  // compressed: mWidth bytes of a PNG or JPEG file
      const auto* bytes = reinterpret_cast<const uint8_t*>(t.pcData);
      return std::make_shared<const Texture>(decode_texture(std::vector<uint8_t>(bytes, bytes + t.mWidth), where));
    }
    // Raw BGRA texels, taken as sRGB-encoded like a decoded file's.
    std::vector<uint8_t> rgb(size_t(t.mWidth) * t.mHeight * 3);
    for (size_t i = 0; i < size_t(t.mWidth) * t.mHeight; ++i) {
      rgb[3 * i] = t.pcData[i].r;
      rgb[3 * i + 1] = t.pcData[i].g;
      rgb[3 * i + 2] = t.pcData[i].b;
    }
    return std::make_shared<const Texture>(mesh_io::linear_texture({t.mWidth, t.mHeight, std::move(rgb)}, where));
  }

  const aiScene& scene_;
  fs::path file_;
  std::map<std::string, std::shared_ptr<const Texture>> cache_;
};

struct MaterialRead {
  Material material;
  unsigned uv_channel = 0;
};

MaterialRead read_material(const aiMaterial& m, uint32_t index, TextureCache& textures) {
  MaterialRead out;
  aiString name;
  out.material.name = m.Get(AI_MATKEY_NAME, name) == AI_SUCCESS && name.length > 0 ? std::string(name.C_Str())
                                                                                    : "material" + std::to_string(index);
  aiColor4D colour;
  const bool has_colour = m.Get(AI_MATKEY_BASE_COLOR, colour) == AI_SUCCESS ||
                          m.Get(AI_MATKEY_COLOR_DIFFUSE, colour) == AI_SUCCESS;
  aiString texture;
  unsigned uv = 0;
  const bool has_texture = m.GetTexture(aiTextureType_BASE_COLOR, 0, &texture, nullptr, &uv) == AI_SUCCESS ||
                           m.GetTexture(aiTextureType_DIFFUSE, 0, &texture, nullptr, &uv) == AI_SUCCESS;
  if (has_texture && texture.length > 0) {
    out.material.texture = textures.get(texture.C_Str());
    out.uv_channel = uv;
  }
  // A texture multiplies the colour factor, which defaults to white then (glTF, MTL).
  if (has_colour) out.material.albedo = linear_rgb(colour);
  else if (out.material.texture) out.material.albedo = Eigen::Vector3f::Ones();
  // The visible albedo as the stand-in for the near-infrared one: the factor's luminance,
  // times the texture's mean luminance (the factor alone is white for most textured ones).
  const auto luminance = [](float r, float g, float b) { return 0.2126f * r + 0.7152f * g + 0.0722f * b; };
  const Eigen::Vector3f& a = out.material.albedo;
  float reflectance = luminance(a.x(), a.y(), a.z());
  if (const Texture* t = out.material.texture.get()) {
    double sum = 0;
    for (size_t i = 0; i + 2 < t->rgb.size(); i += 3) sum += luminance(t->rgb[i], t->rgb[i + 1], t->rgb[i + 2]);
    reflectance *= float(sum / double(t->rgb.size() / 3));
  }
  out.material.lidar_reflectance = std::clamp(reflectance, 0.0f, 1.0f);
  return out;
}

// One aiMesh as a Mesh of its triangles (none for a mesh of points or lines, which are
// counted in `dropped`).
Mesh read_mesh(const aiMesh& in, const MaterialRead& material, const std::string& where, size_t& dropped) {
  Mesh mesh;
  mesh.materials = {material.material};
  mesh.positions.reserve(in.mNumVertices);
  for (unsigned i = 0; i < in.mNumVertices; ++i) {
    const aiVector3D& p = in.mVertices[i];
    mesh.positions.emplace_back(p.x, p.y, p.z);
  }
  const aiVector3D* uv = material.uv_channel < AI_MAX_NUMBER_OF_TEXTURECOORDS ? in.mTextureCoords[material.uv_channel]
                                                                             : nullptr;
  for (unsigned f = 0; f < in.mNumFaces; ++f) {
    const aiFace& face = in.mFaces[f];
    if (face.mNumIndices != 3) {
      ++dropped;
      continue;
    }
    std::array<uint32_t, 3> t{face.mIndices[0], face.mIndices[1], face.mIndices[2]};
    mesh.triangles.push_back(t);
    if (uv && material.material.texture) {
      std::array<Eigen::Vector2f, 3> c;
      for (int k = 0; k < 3; ++k)
        c[size_t(k)] = t[size_t(k)] < in.mNumVertices ? Eigen::Vector2f(uv[t[size_t(k)]].x, uv[t[size_t(k)]].y)
                                                      : Eigen::Vector2f::Zero();
      mesh.texcoords.push_back(c);
    }
  }
  bool normals_ok = in.mNormals != nullptr;
  for (unsigned i = 0; normals_ok && i < in.mNumVertices; ++i) {
    const Eigen::Vector3f n(in.mNormals[i].x, in.mNormals[i].y, in.mNormals[i].z);
    normals_ok = n.allFinite() && n.squaredNorm() > 0;
    if (normals_ok) mesh.normals.push_back(n.normalized());
  }
  if (in.mNormals && !normals_ok) {
    mesh.normals.clear();
    log_warning(where, ": non-finite or zero vertex normals are ignored (flat shading)");
  }
  if (in.mColors[0]) {
    for (unsigned i = 0; i < in.mNumVertices; ++i) mesh.colors.push_back(linear_rgb(in.mColors[0][i]));
  }
  return mesh;
}

// The process-wide lock: Assimp's importers share a default logger and format registries.
std::mutex& assimp_mutex() {
  static std::mutex m;
  return m;
}

// The format's up and forward axes as Assimp gives them (ImportOptions::up).
void format_axes(const aiScene& scene, const std::string& ext, FileAsset& out) {
  if (ext == ".gltf" || ext == ".glb" || ext == ".dae") {
    out.up = Axis::pos_y;
    out.forward = Axis::pos_z;
    return;
  }
  if (ext != ".fbx") return;
  out.up = Axis::pos_y;
  out.forward = Axis::pos_z;
  int up = 1, up_sign = 1, front = 2, front_sign = 1;
  if (!scene.mMetaData) return;
  scene.mMetaData->Get("UpAxis", up);
  scene.mMetaData->Get("UpAxisSign", up_sign);
  scene.mMetaData->Get("FrontAxis", front);
  scene.mMetaData->Get("FrontAxisSign", front_sign);
  const auto axis = [](int a, int sign) {
    static const Axis pos[] = {Axis::pos_x, Axis::pos_y, Axis::pos_z};
    static const Axis neg[] = {Axis::neg_x, Axis::neg_y, Axis::neg_z};
    return a >= 0 && a <= 2 ? (sign < 0 ? neg[a] : pos[a]) : Axis::auto_detect;
  };
  // FBX states its unit in centimetres (UnitScaleFactor 1: cm, 100: m); Assimp leaves the
  // coordinates in it.
  double cm = 0;
  float cm_as_float = 0;  // Assimp stores it as either type
  if (!scene.mMetaData->Get("UnitScaleFactor", cm) && scene.mMetaData->Get("UnitScaleFactor", cm_as_float))
    cm = cm_as_float;
  if (std::isfinite(cm) && cm > 0) out.metres_per_unit = cm / 100.0;
  const Axis u = axis(up, up_sign), f = axis(front, front_sign);
  if (u != Axis::auto_detect && f != Axis::auto_detect && up != front) {
    out.up = u;
    out.forward = f;
  }
}

void walk(const aiNode& node, const Eigen::Affine3d& parent, std::vector<std::string> names,
          const std::vector<uint32_t>& mesh_of, FileAsset& out, int depth, const fs::path& file) {
  if (depth > 1024) throw Error("node hierarchy deeper than 1024 levels", file.string());
  const Eigen::Affine3d world = parent * to_eigen(node.mTransformation);
  names.insert(names.begin(), node.mName.length > 0 ? node.mName.C_Str() : "node");
  for (unsigned i = 0; i < node.mNumMeshes; ++i) {
    const unsigned m = node.mMeshes[i];
    if (m >= mesh_of.size()) throw Error("node " + names.front() + " refers to a mesh past the file's", file.string());
    if (mesh_of[m] == SCL_NO_HIT) continue;  // points or lines only
    out.nodes.push_back({mesh_of[m], world, names});
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c)
    if (node.mChildren[c]) walk(*node.mChildren[c], world, names, mesh_of, out, depth + 1, file);
}

}  // namespace

bool read_by_assimp(const fs::path& file) {
  const std::string ext = lower_extension(file);
  if (ext.empty() || ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".off") return false;
  std::lock_guard lock(assimp_mutex());
  return Assimp::Importer().IsExtensionSupported(ext);
}

FileAsset read_in_process(const fs::path& file) {
  const std::string where = file.string();
  if (!fs::is_regular_file(file)) throw Error("file not found", where);
  std::lock_guard lock(assimp_mutex());
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      file.string(), aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure);
  if (!scene) throw Error(std::string("Assimp cannot read the file: ") + importer.GetErrorString(), where);
  if (!scene->mRootNode) throw Error("the file has no node hierarchy", where);
  FileAsset out;
  format_axes(*scene, lower_extension(file), out);
  TextureCache textures(*scene, file);
  std::vector<MaterialRead> materials;
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) materials.push_back(read_material(*scene->mMaterials[i], i, textures));
  if (materials.empty()) materials.push_back({});
  std::vector<uint32_t> mesh_of(scene->mNumMeshes, SCL_NO_HIT);
  size_t dropped = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh& in = *scene->mMeshes[i];
    const MaterialRead& material = materials[in.mMaterialIndex < materials.size() ? in.mMaterialIndex : 0];
    const std::string name = in.mName.length > 0 ? in.mName.C_Str() : "mesh" + std::to_string(i);
    const std::string at = where + ", mesh \"" + name + "\"";
    Mesh mesh = read_mesh(in, material, at, dropped);
    if (mesh.triangles.empty()) continue;
    mesh.validate(at);
    mesh_of[i] = uint32_t(out.meshes.size());
    out.meshes.push_back(std::move(mesh));
    out.mesh_names.push_back(name);
  }
  if (out.meshes.empty()) throw Error("the file has no triangles", where);
  walk(*scene->mRootNode, Eigen::Affine3d::Identity(), {}, mesh_of, out, 0, file);
  if (out.nodes.empty()) throw Error("no node of the file places a mesh", where);
  if (dropped > 0) log_warning(where, ": ", dropped, " point and line primitives are dropped (no surface to hit)");
  size_t triangles = 0;
  for (const FileNode& n : out.nodes) triangles += out.meshes[n.mesh].triangles.size();
  log_info("loaded model ", where, ": ", out.meshes.size(), " meshes, ", out.nodes.size(), " instances, ", triangles,
           " instanced triangles, ", materials.size(), " material(s)");
  return out;
}

}  // namespace sensorcl::asset_io
