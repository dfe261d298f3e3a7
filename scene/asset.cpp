// Import options and instances (scene/asset.hpp): a reader's FileAsset, in the file's
// units and axes, becomes an Asset in SensorCL's.
#include "sensorcl/scene/asset.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/asset_detail.hpp"
#include "sensorcl/scene/mesh_io.hpp"

namespace sensorcl {

namespace {

Eigen::Vector3f axis_vector(Axis a) {
  switch (a) {
    case Axis::pos_x: return Eigen::Vector3f::UnitX();
    case Axis::neg_x: return -Eigen::Vector3f::UnitX();
    case Axis::pos_y: return Eigen::Vector3f::UnitY();
    case Axis::neg_y: return -Eigen::Vector3f::UnitY();
    case Axis::pos_z: return Eigen::Vector3f::UnitZ();
    case Axis::neg_z: return -Eigen::Vector3f::UnitZ();
    case Axis::auto_detect: break;
  }
  return Eigen::Vector3f::Zero();
}

bool parallel(Axis a, Axis b) { return std::abs(axis_vector(a).dot(axis_vector(b))) > 0.5f; }

// "car" matches "Car", "car.001" and "car_body", not "cart".
bool name_matches(const std::string& key, const std::string& name) {
  if (key.empty() || name.size() < key.size()) return false;
  for (size_t i = 0; i < key.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(key[i])) != std::tolower(static_cast<unsigned char>(name[i])))
      return false;
  return name.size() == key.size() || !std::isalnum(static_cast<unsigned char>(name[key.size()]));
}

// The value of the longest key matching `name`, or nullptr.
template <class T>
const T* lookup(const std::vector<std::pair<std::string, T>>& map, const std::string& name) {
  const std::pair<std::string, T>* best = nullptr;
  for (const auto& entry : map)
    if (name_matches(entry.first, name) && (!best || entry.first.size() > best->first.size())) best = &entry;
  return best ? &best->second : nullptr;
}

bool is_rotation(const Eigen::Matrix3d& m) {
  return (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 && m.determinant() > 0;
}

// A copy of `mesh` with `linear` applied to its vertices (normals by the inverse transpose;
// a mirror reverses the winding so that faces keep facing out).
void flip(Mesh& mesh) {
  for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
  for (auto& t : mesh.texcoords) std::swap(t[1], t[2]);
}

Mesh baked(const Mesh& mesh, const Eigen::Matrix3d& linear) {
  Mesh out = mesh;
  const Eigen::Matrix3f l = linear.cast<float>();
  const Eigen::Matrix3f n = linear.inverse().transpose().cast<float>();
  for (auto& p : out.positions) p = l * p;
  for (auto& v : out.normals) v = (n * v).normalized();
  if (linear.determinant() < 0) flip(out);
  return out;
}

uint32_t class_of(const ImportOptions& options, const asset_io::FileNode& node, const Mesh& mesh,
                  const std::string& mesh_name) {
  std::vector<std::string> names = node.names;
  names.push_back(mesh_name);
  if (mesh.materials.size() == 1) names.push_back(mesh.materials[0].name);
  for (const std::string& name : names)
    if (const uint32_t* id = lookup(options.class_ids, name)) return *id;
  return options.default_class_id;
}

std::string path_of(const asset_io::FileNode& node) {
  std::string path;
  for (auto it = node.names.rbegin(); it != node.names.rend(); ++it) path += (path.empty() ? "" : "/") + *it;
  return path;
}

void recentre(Asset& asset, ImportOptions::Recentre how) {
  if (how == ImportOptions::Recentre::none) return;
  Eigen::AlignedBox3f box;
  for (const AssetInstance& inst : asset.instances)
    for (const auto& p : asset.meshes[inst.mesh].positions) box.extend(inst.object_to_asset * p);
  if (box.isEmpty()) return;
  Eigen::Vector3f origin = box.center();
  if (how == ImportOptions::Recentre::base) origin.z() = box.min().z();
  for (AssetInstance& inst : asset.instances) inst.object_to_asset.pretranslate(-origin);
}

// Removes the meshes no instance uses (every use was baked, or no node placed them), and
// gives the rest unique names.
void drop_unused(Asset& asset) {
  std::vector<uint32_t> index(asset.meshes.size(), SCL_NO_HIT);
  for (const AssetInstance& inst : asset.instances) index[inst.mesh] = 0;
  std::vector<Mesh> meshes;
  std::vector<std::string> names;
  for (size_t i = 0; i < index.size(); ++i)
    if (index[i] == 0) {
      index[i] = uint32_t(meshes.size());
      meshes.push_back(std::move(asset.meshes[i]));
      names.push_back(std::move(asset.mesh_names[i]));
    }
  for (AssetInstance& inst : asset.instances) inst.mesh = index[inst.mesh];
  asset.meshes = std::move(meshes);
  asset.mesh_names = std::move(names);
  // A file mesh baked in several ways appears several times: name each after its first use.
  std::map<std::string, int> uses;
  for (const std::string& name : asset.mesh_names) ++uses[name];
  std::vector<bool> renamed(asset.meshes.size(), false);
  for (const AssetInstance& inst : asset.instances)
    if (uses[asset.mesh_names[inst.mesh]] > 1 && !renamed[inst.mesh]) {
      asset.mesh_names[inst.mesh] += "@" + inst.name;
      renamed[inst.mesh] = true;
    }
}

// Turns the reader's meshes and nodes into the asset: options.scale and the axis rotation
// lead every node transform; what of it is not rigid is baked into a mesh copy, and nodes
// whose transform is singular are left out (with a warning).
Asset finish(asset_io::FileAsset file, const ImportOptions& options, const std::string& where) {
  Axis up = options.up == Axis::auto_detect ? file.up : options.up;
  Axis forward = options.forward == Axis::auto_detect ? file.forward : options.forward;
  if (options.forward == Axis::auto_detect && parallel(up, forward))
    forward = parallel(up, Axis::pos_x) ? Axis::pos_y : Axis::pos_x;
  const double scale = double(options.scale) * (options.file_units ? file.metres_per_unit : 1.0);
  const Eigen::Matrix3d to_sensorcl = axis_rotation(up, forward, where).cast<double>() * scale;
  Asset asset;
  for (Mesh& mesh : file.meshes) {
    if (options.flip_winding) flip(mesh);
    for (Material& m : mesh.materials)
      if (const float* r = lookup(options.lidar_reflectance, m.name)) m.lidar_reflectance = *r;
  }
  asset.meshes = std::move(file.meshes);
  asset.mesh_names = std::move(file.mesh_names);
  std::map<std::pair<uint32_t, std::array<double, 9>>, uint32_t> copies;  // (mesh, baked linear) -> copy
  size_t hidden = 0;
  for (const asset_io::FileNode& node : file.nodes) {
    Eigen::Affine3d world = node.node_to_file;
    world.linear() = to_sensorcl * world.linear();
    world.translation() = to_sensorcl * world.translation();
    AssetInstance inst;
    inst.mesh = node.mesh;
    inst.name = path_of(node);
    inst.class_id = class_of(options, node, asset.meshes[node.mesh], asset.mesh_names[node.mesh]);
    const double det = world.linear().determinant();
    if (!(std::abs(det) > 1e-18)) {  // a node hidden by a zero scale: nothing to hit
      ++hidden;
      continue;
    }
    // A uniform scale times a rotation (every node of a file in centimetres) bakes only the
    // scale, so that the nodes sharing a mesh still share one copy; the rest bakes whole.
    const double uniform = std::cbrt(det);
    const bool rotation_left = is_rotation(world.linear() / uniform);
    const Eigen::Matrix3d bake = rotation_left ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() * uniform) : world.linear();
    const Eigen::Matrix3d keep = rotation_left ? Eigen::Matrix3d(world.linear() / uniform) : Eigen::Matrix3d::Identity();
    if (!bake.isIdentity(1e-12)) {
      std::array<double, 9> key;
      Eigen::Map<Eigen::Matrix3d>(key.data()) = bake;
      auto [it, added] = copies.try_emplace({node.mesh, key}, uint32_t(asset.meshes.size()));
      if (added) {
        asset.meshes.push_back(baked(asset.meshes[node.mesh], bake));
        asset.mesh_names.push_back(asset.mesh_names[node.mesh]);
      }
      inst.mesh = it->second;
    }
    Eigen::Affine3d rigid = Eigen::Affine3d::Identity();
    rigid.linear() = keep;
    rigid.translation() = world.translation();
    inst.object_to_asset = rigid.cast<float>();
    asset.instances.push_back(std::move(inst));
  }
  if (hidden > 0) log_warning(where, ": ", hidden, " node(s) with a singular transform (a zero scale) are left out");
  if (asset.instances.empty()) throw Error("every node that places a mesh has a singular transform", where);
  drop_unused(asset);
  recentre(asset, options.recentre);
  return asset;
}

asset_io::FileAsset read_with_openmesh(const std::filesystem::path& file) {
  asset_io::FileAsset out;
  out.meshes.push_back(load_mesh(file));
  out.mesh_names.push_back(file.stem().string());
  asset_io::FileNode node;
  node.names = {file.stem().string()};
  out.nodes.push_back(node);
  return out;
}

}  // namespace

void ImportOptions::validate(const std::string& where) const {
  if (!(std::isfinite(scale) && scale > 0)) throw Error("import scale must be > 0 and finite", where);
  if (up != Axis::auto_detect && forward != Axis::auto_detect && parallel(up, forward))
    throw Error("import up and forward axes must be perpendicular", where);
  if (!(timeout_s > 0)) throw Error("import timeout must be > 0", where);
  for (const auto& [name, r] : lidar_reflectance)
    if (!(r >= 0 && r <= 1)) throw Error("lidar reflectance of \"" + name + "\" must be in 0..1", where);
}

Eigen::Matrix3f axis_rotation(Axis up, Axis forward, const std::string& where) {
  if (up == Axis::auto_detect || forward == Axis::auto_detect)
    throw Error("axis_rotation needs explicit axes", where);
  if (parallel(up, forward)) throw Error("import up and forward axes must be perpendicular", where);
  const Eigen::Vector3f u = axis_vector(up), f = axis_vector(forward);
  Eigen::Matrix3f r;
  r.row(0) = f;            // forward -> +x
  r.row(1) = u.cross(f);   // left -> +y (right-handed: y = z x x)
  r.row(2) = u;            // up -> +z
  return r;
}

size_t Asset::triangle_count() const {
  size_t n = 0;
  for (const Mesh& m : meshes) n += m.triangles.size();
  return n;
}

Mesh Asset::flatten() const {
  Mesh out;
  bool first = true;
  for (const AssetInstance& inst : instances) {
    Mesh m = meshes[inst.mesh];
    const Eigen::Matrix3f r = inst.object_to_asset.linear();
    for (auto& p : m.positions) p = inst.object_to_asset * p;
    for (auto& n : m.normals) n = r * n;
    if (first) out = std::move(m);
    else out.append(m);
    first = false;
  }
  return out;
}

Asset import_asset(const std::filesystem::path& file, const ImportOptions& options) {
  options.validate(file.string());
  asset_io::FileAsset read =
      asset_io::read_by_assimp(file) ? asset_io::read_with_assimp(file, options.timeout_s) : read_with_openmesh(file);
  return finish(std::move(read), options, file.string());
}

std::vector<InstanceId> add_asset(Scene& scene, const Asset& asset, const Eigen::Affine3f& asset_to_world,
                                  uint32_t user_id, const std::string& mesh_name_prefix) {
  std::vector<MeshId> ids(asset.meshes.size(), SCL_NO_HIT);
  std::vector<InstanceId> out;
  for (const AssetInstance& inst : asset.instances) {
    if (ids[inst.mesh] == SCL_NO_HIT)
      ids[inst.mesh] = scene.add_mesh(asset.meshes[inst.mesh], mesh_name_prefix + asset.mesh_names[inst.mesh]);
    out.push_back(scene.add_instance(ids[inst.mesh], asset_to_world * inst.object_to_asset, user_id, inst.class_id));
  }
  return out;
}

}  // namespace sensorcl
