// STL files, ASCII and binary.
//
// Binary or ASCII is decided as OpenMesh does: a file of exactly 84 + 50 n bytes (n from its
// header) is binary, anything else must start with "solid". Every facet is kept in file order,
// duplicate and degenerate ones included: OpenMesh's reader merges equal vertices and drops
// facets whose corners merged, so the facets scanned here are put back afterwards
// (restore_stl_facets). Facet normals are not read; non-finite vertices are errors.
#include <bit>
#include <cmath>
#include <unordered_map>

#include "sensorcl/engine/base/text_encoding.hpp"
#include "sensorcl/scene/mesh_io_detail.hpp"

namespace sensorcl::mesh_io {
namespace {

// ---------------------------------------------------------------------------------------
// STL scan. Every facet is read here, because OpenMesh's STL reader merges equal vertices and
// then drops facets whose corners merged; the facets recorded here put them back in order.
// Binary or ASCII is decided as OpenMesh does (file size 84 + 50 n means binary).
// ---------------------------------------------------------------------------------------

uint32_t le32(const char* p) {
  return static_cast<uint32_t>(read_unsigned(string_view(p, 4), 0, 4, false));
}

void scan_stl_binary(string_view data, size_t facets, Expected& ex, const fs::path& file) {
  ex.stl_facets.resize(facets);
  for (size_t f = 0; f < facets; ++f)
    for (size_t c = 0; c < 3; ++c)
      for (size_t k = 0; k < 3; ++k) {
        const float v =
            std::bit_cast<float>(le32(data.data() + 84 + 50 * f + 12 * (c + 1) + 4 * k));
        if (!std::isfinite(v))
          fail("facet " + std::to_string(f) + " has a vertex that is not finite (NaN or Inf)",
               file);
        ex.stl_facets[f][c][static_cast<Eigen::Index>(k)] = v;
      }
}

// OpenMesh starts a facet at any line containing "outer" or "OUTER" and takes the next three
// lines as its vertices; a line that merely mentions it ("solid outer_wall") would be misread.
bool starts_facet(string_view line, size_t number, const fs::path& file) {
  if (lower(line).find("outer") == std::string::npos) return false;
  const bool openmesh_sees_it =
      line.find("outer") != string_view::npos || line.find("OUTER") != string_view::npos;
  if (!openmesh_sees_it || lower(split(line)[0]) != "outer")
    fail(at_line(number) + quote(line) +
             " mentions 'outer' outside an 'outer loop' line; "
             "OpenMesh's STL reader would misread it",
         file);
  return true;
}

Eigen::Vector3f read_stl_vertex(LineReader& lines, size_t facet, const fs::path& file) {
  string_view line;
  if (!lines.next(line)) fail("STL file is truncated inside facet " + std::to_string(facet), file);
  const auto t = split(line);
  if (t.size() != 4 || lower(t[0]) != "vertex")
    fail(at_line(lines.number()) + "expected 'vertex x y z' (facet " + std::to_string(facet) + ")",
         file);
  Eigen::Vector3f v;
  for (int k = 0; k < 3; ++k) {
    float value = 0.0f;
    const Number n = parse_real(t[static_cast<size_t>(k) + 1], value);
    if (n == Number::non_finite)
      fail("facet " + std::to_string(facet) + " has a vertex that is not finite (NaN or Inf)",
           file);
    if (n == Number::malformed) fail(at_line(lines.number()) + "malformed vertex coordinate", file);
    v[k] = value;
  }
  return v;
}

void scan_stl_ascii(string_view data, Expected& ex, const fs::path& file) {
  LineReader lines(data);
  string_view line;
  while (lines.next(line)) {
    if (!starts_facet(line, lines.number(), file)) continue;
    std::array<Eigen::Vector3f, 3> facet;
    for (auto& corner : facet) corner = read_stl_vertex(lines, ex.stl_facets.size(), file);
    ex.stl_facets.push_back(facet);
  }
}

std::string stl_binary_hint(string_view data) {
  if (data.size() < 84) return "the file is shorter than a binary STL header (84 bytes)";
  const uint64_t n = le32(data.data() + 80);
  return "as binary STL its header declares " + std::to_string(n) +
         " facets, which need 84 + 50 * " + std::to_string(n) + " = " +
         std::to_string(84 + 50 * n) + " bytes, but the file has " + std::to_string(data.size()) +
         " bytes";
}
}  // namespace

Expected scan_stl(std::string& data, const fs::path& file) {
  Expected ex;
  if (data.size() >= 84 && data.size() == 84 + 50 * uint64_t{le32(data.data() + 80)}) {
    scan_stl_binary(data, (data.size() - 84) / 50, ex, file);
    ex.stl_binary = true;
  } else {
    check_text_encoding(data, file.string());
    const size_t start = data.find_first_not_of(kSpace);
    if (start == std::string::npos || lower(string_view(data).substr(start, 5)) != "solid")
      fail("not an STL file: it does not start with 'solid' like ASCII STL, and " +
               stl_binary_hint(data),
           file);
    scan_stl_ascii(data, ex, file);
    if (ex.stl_facets.empty())
      fail("STL file has no facets, so the mesh has no faces (" + stl_binary_hint(data) + ")",
           file);
  }
  if (ex.stl_facets.empty()) fail("binary STL file has no facets, so the mesh has no faces", file);
  ex.faces = ex.triangles = ex.stl_facets.size();
  ex.memory = std::move(data);
  return ex;
}

namespace {

struct PositionHash {
  size_t operator()(const std::array<uint32_t, 3>& k) const {
    return (size_t{k[0]} * 73856093u) ^ (size_t{k[1]} * 19349663u) ^ (size_t{k[2]} * 83492791u);
  }
};

bool same_facet(std::span<const uint32_t> read, const std::array<uint32_t, 3>& t) {
  return read.size() == 3 && read[0] == t[0] && read[1] == t[1] && read[2] == t[2];
}

std::array<uint32_t, 3> position_key(const Eigen::Vector3f& p) {
  std::array<uint32_t, 3> key{};
  for (int k = 0; k < 3; ++k)
    key[static_cast<size_t>(k)] = std::bit_cast<uint32_t>(p[k] == 0.f ? 0.f : p[k]);
  return key;
}
}  // namespace

// Rebuilds the STL triangle list from the file's facets, using the vertices OpenMesh merged.
// Facets OpenMesh kept must match its triangles one for one; the ones it dropped (corners
// that merged) are put back in their place.
void restore_stl_facets(Mesh& mesh, const Polygons& read, const Expected& ex, const fs::path& file) {
  std::unordered_map<std::array<uint32_t, 3>, uint32_t, PositionHash> index;
  for (size_t i = 0; i < mesh.positions.size(); ++i)
    index.emplace(position_key(mesh.positions[i]), static_cast<uint32_t>(i));
  std::vector<std::array<uint32_t, 3>> triangles;
  triangles.reserve(ex.stl_facets.size());
  size_t kept = 0;
  for (size_t f = 0; f < ex.stl_facets.size(); ++f) {
    std::array<uint32_t, 3> t{};
    for (size_t c = 0; c < 3; ++c) {
      const auto it = index.find(position_key(ex.stl_facets[f][c]));
      if (it == index.end())
        fail("OpenMesh's STL reader lost a vertex of facet " + std::to_string(f), file);
      t[c] = it->second;
    }
    const bool degenerate = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (!degenerate && (kept >= read.size() || !same_facet(read.face(kept++), t)))
      fail("OpenMesh's STL reader disagrees with the file at facet " + std::to_string(f), file);
    triangles.push_back(t);
  }
  if (kept != read.size())
    fail("OpenMesh's STL reader delivered more facets than the file has", file);
  mesh.triangles = std::move(triangles);
}

}  // namespace sensorcl::mesh_io
