#include "scene/mesh.hpp"

#include <cmath>

#include "engine/error.hpp"

namespace sensorcl {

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
  if (!colors.empty() && colors.size() != n)
    throw Error("colors array does not match the vertex count", where);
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
