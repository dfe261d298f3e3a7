#include "sensorcl/scene/mesh.hpp"

#include <cmath>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

void Texture::validate(const std::string& where) const {
  const std::string at = where + (path.empty() ? std::string() : ", texture " + path);
  if (width == 0 || height == 0) throw Error("texture has no texels", at);
  // Sides are bounded first, so that the product below cannot wrap (the samplers index
  // texels with 32-bit integers, kernels/surface.h).
  if (width > kMaxSide || height > kMaxSide)
    throw Error("texture is " + std::to_string(width) + " x " + std::to_string(height) + " texels; at most " +
                    std::to_string(kMaxSide) + " per side",
                at);
  if (rgb.size() != size_t(width) * height * 3)
    throw Error("texture has " + std::to_string(rgb.size()) + " floats for " + std::to_string(width) + " x " +
                    std::to_string(height) + " RGB texels",
                at);
  for (float c : rgb)
    if (!std::isfinite(c)) throw Error("texture has a non-finite texel", at);
}

void Mesh::validate(const std::string& where) const {
  if (triangles.empty()) throw Error("mesh has no faces", where);
  if (materials.empty()) throw Error("mesh has no material", where);
  for (size_t i = 0; i < positions.size(); ++i)
    if (!positions[i].allFinite())
      throw Error("vertex " + std::to_string(i) + " is not finite (NaN or Inf)", where);
  const size_t n = positions.size();
  for (size_t f = 0; f < triangles.size(); ++f)
    for (uint32_t v : triangles[f])
      if (v >= n)
        throw Error("face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                        " but the mesh has " + std::to_string(n) + " vertices",
                    where);
  if (!normals.empty() && normals.size() != n)
    throw Error("normals array does not match the vertex count", where);
  // Shading and lidar intensity interpolate these (kernels/surface.h): a NaN
  // would turn every hit near that vertex into NaN.
  for (size_t i = 0; i < normals.size(); ++i)
    if (!normals[i].allFinite())
      throw Error("normal of vertex " + std::to_string(i) + " is not finite (NaN or Inf)", where);
  if (!colors.empty() && colors.size() != n)
    throw Error("colors array does not match the vertex count", where);
  if (!texcoords.empty()) {
    if (texcoords.size() != triangles.size())
      throw Error("texcoords array does not match the triangle count", where);
    for (size_t f = 0; f < texcoords.size(); ++f)
      for (const Eigen::Vector2f& uv : texcoords[f])
        if (!uv.allFinite()) throw Error("texture coordinate of face " + std::to_string(f) + " is not finite", where);
  }
  for (const Material& m : materials)
    if (m.texture) m.texture->validate(where + ", material '" + m.name + "'");
  if (!face_materials.empty()) {
    if (face_materials.size() != triangles.size())
      throw Error("face material array does not match the triangle count", where);
    for (size_t f = 0; f < face_materials.size(); ++f)
      if (face_materials[f] >= materials.size())
        throw Error("face " + std::to_string(f) + " uses material " +
                        std::to_string(face_materials[f]) + " of " + std::to_string(materials.size()),
                    where);
  }
}

void Mesh::append(const Mesh& other) {
  const auto base = static_cast<uint32_t>(positions.size());
  const auto mat_base = static_cast<uint32_t>(materials.size());
  const bool had_faces = !triangles.empty();
  // Keep optional per-vertex arrays consistent: fill with defaults where one side lacks them.
  auto merge = [&](std::vector<Eigen::Vector3f>& mine, const std::vector<Eigen::Vector3f>& theirs,
                   const Eigen::Vector3f& fill) {
    if (mine.empty() && theirs.empty()) return;
    if (mine.empty()) mine.assign(base, fill);
    if (theirs.empty()) mine.insert(mine.end(), other.positions.size(), fill);
    else mine.insert(mine.end(), theirs.begin(), theirs.end());
  };
  merge(normals, other.normals, Eigen::Vector3f::Zero());
  merge(colors, other.colors, Eigen::Vector3f::Ones());
  if (!texcoords.empty() || !other.texcoords.empty()) {
    const std::array<Eigen::Vector2f, 3> zero{Eigen::Vector2f::Zero(), Eigen::Vector2f::Zero(), Eigen::Vector2f::Zero()};
    texcoords.resize(triangles.size(), zero);
    if (other.texcoords.empty()) texcoords.insert(texcoords.end(), other.triangles.size(), zero);
    else texcoords.insert(texcoords.end(), other.texcoords.begin(), other.texcoords.end());
  }
  positions.insert(positions.end(), other.positions.begin(), other.positions.end());
  if (had_faces && face_materials.empty()) face_materials.assign(triangles.size(), 0u);
  for (size_t f = 0; f < other.triangles.size(); ++f) {
    const auto& t = other.triangles[f];
    triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
    face_materials.push_back(mat_base + other.material_of(f));
  }
  materials.insert(materials.end(), other.materials.begin(), other.materials.end());
}

}  // namespace sensorcl
