// Polygons and attributes through load_mesh: concave and keyhole faces in OBJ, PLY and OFF
// are triangulated to cover exactly the face (areas computed here, rays cast by a
// brute-force ray-triangle test written here; the fan of the same face is the negative
// control), harmless oddities load with a warning (captured through the logger's sink), and
// PLY texture coordinates and vertex colours land on the right corners.
#include <doctest/doctest.h>

#include <array>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/mesh_io.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

using Tri = std::array<uint32_t, 3>;

fs::path write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << bytes;
  REQUIRE(out.good());
  return path;
}

// Records warnings while alive.
class Warnings {
public:
  Warnings() : previous_(log_level()) {
    set_log_level(LogLevel::Warning);
    set_log_sink([this](LogLevel level, std::string_view text) {
      if (level == LogLevel::Warning) lines_.emplace_back(text);
    });
  }
  ~Warnings() {
    set_log_sink(nullptr);
    set_log_level(previous_);
  }
  Warnings(const Warnings&) = delete;
  Warnings& operator=(const Warnings&) = delete;
  bool has(const std::string& part) const {
    for (const std::string& line : lines_)
      if (line.find(part) != std::string::npos) return true;
    return false;
  }
  size_t size() const { return lines_.size(); }

private:
  LogLevel previous_;
  std::vector<std::string> lines_;
};

double area(const Mesh& m, const Tri& t) {
  const Eigen::Vector3d a = m.positions[t[0]].cast<double>(), b = m.positions[t[1]].cast<double>(),
                        c = m.positions[t[2]].cast<double>();
  return 0.5 * (b - a).cross(c - a).norm();
}

double total_area(const Mesh& m) {
  double sum = 0;
  for (const Tri& t : m.triangles) sum += area(m, t);
  return sum;
}

// Moller-Trumbore in double: triangles crossed by the vertical ray down through (x, y).
int hits_at(const Mesh& m, const std::vector<Tri>& tris, double x, double y) {
  const Eigen::Vector3d o(x, y, 10), d(0, 0, -1);
  int n = 0;
  for (const Tri& t : tris) {
    const Eigen::Vector3d a = m.positions[t[0]].cast<double>();
    const Eigen::Vector3d e1 = m.positions[t[1]].cast<double>() - a, e2 = m.positions[t[2]].cast<double>() - a;
    const Eigen::Vector3d q = d.cross(e2), s = o - a, r = s.cross(e1);
    const double det = e1.dot(q);
    if (det == 0) continue;
    const double u = s.dot(q) / det, v = d.dot(r) / det;
    n += (u >= 0 && v >= 0 && u + v <= 1 && e2.dot(r) / det > 0) ? 1 : 0;
  }
  return n;
}

// The L of tests/test_triangulate.cpp: [0, 2]^2 without the notch [1, 2] x [1, 2], listed
// from (2, 1) so that the fan from the first corner covers the notch.
const char* kLVertices = "2 1 0\n1 1 0\n1 2 0\n0 2 0\n0 0 0\n2 0 0\n";

struct Probe {
  double x, y;
  int hits;  // triangles a vertical ray through (x, y) must cross: 1 inside, 0 in a notch or hole
};

// `triangles` triangles of total area `area`, and each probe's ray crossing as many.
void check_cover(const Mesh& m, size_t triangles, double area, const std::vector<Probe>& probes) {
  REQUIRE(m.triangles.size() == triangles);
  CHECK(total_area(m) == doctest::Approx(area));
  for (const Probe& p : probes) {
    CAPTURE(p.x);
    CAPTURE(p.y);
    CHECK(hits_at(m, m.triangles, p.x, p.y) == p.hits);
  }
}

// The L's loaded triangles: 4, area 3, inside hit once, the notch missed.
void check_l(const Mesh& m) {
  check_cover(m, 4, 3.0, {{0.31, 0.67, 1}, {1.73, 0.41, 1}, {0.43, 1.71, 1}, {1.2, 1.1, 0}, {1.6, 1.7, 0}});
  // Negative control: the fan the loader used to make hits the notch.
  const std::vector<Tri> fan = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}};
  CHECK(hits_at(m, fan, 1.2, 1.1) > 0);
}

std::string prefixed(const char* lines, const char* prefix) {
  std::string out;
  for (const char* p = lines; *p; ++p) {
    if (p == lines || p[-1] == '\n') out += prefix;
    out += *p;
  }
  return out;
}

}  // namespace

TEST_CASE("mesh polygons: an L-shaped face covers the L, not its notch, in OBJ, PLY and OFF") {
  test::TempDir dir("sensorcl-mesh-polygons");
  const Mesh obj = load_mesh(write_file(dir / "l.obj", prefixed(kLVertices, "v ") + "f 1 2 3 4 5 6\n"));
  check_l(obj);
  const std::string ply_header =
      "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  check_l(load_mesh(write_file(dir / "l.ply", ply_header + kLVertices + "6 0 1 2 3 4 5\n")));
  check_l(load_mesh(write_file(dir / "l.off", std::string("OFF\n6 1 0\n") + kLVertices + "6 0 1 2 3 4 5\n")));
  // The triangles keep the face's winding: every one faces +z, as the L does.
  for (const Tri& t : obj.triangles) {
    const Eigen::Vector3f n = (obj.positions[t[1]] - obj.positions[t[0]]).cross(obj.positions[t[2]] - obj.positions[t[0]]);
    CHECK(n.z() > 0);
  }
}

TEST_CASE("mesh polygons: an OBJ keyhole face (repeated corners) loads, and its hole stays open") {
  test::TempDir dir("sensorcl-mesh-polygons");
  Warnings warnings;
  // A 4 x 4 square with a 2 x 2 hole, bridged from corner 1 to hole corner 5 and back.
  const Mesh m = load_mesh(write_file(dir / "keyhole.obj",
                                      "v 0 0 0\nv 4 0 0\nv 4 4 0\nv 0 4 0\nv 1 1 0\nv 3 1 0\nv 3 3 0\nv 1 3 0\n"
                                      "vt 0 0\nvt 1 1\n"
                                      "f 1/1 2/1 3/1 4/1 1/1 5/2 8/2 7/2 6/2 5/2\n"));
  check_cover(m, 8, 12.0, {{2.0, 2.0, 0}, {1.37, 2.61, 0}, {0.37, 0.61, 1}, {3.41, 2.13, 1}, {2.17, 3.53, 1}});
  // Per-corner texture coordinates follow the corners: outline corners (0, 0), hole (1, 1).
  REQUIRE(m.texcoords.size() == 8);
  for (size_t t = 0; t < 8; ++t)
    for (size_t c = 0; c < 3; ++c) CHECK(m.texcoords[t][c] == Eigen::Vector2f::Constant(m.triangles[t][c] < 4 ? 0.f : 1.f));
  CHECK(warnings.size() == 0);
}

TEST_CASE("mesh polygons: zero-area triangles of polygons are kept and reported") {
  test::TempDir dir("sensorcl-mesh-polygons");
  Warnings warnings;
  // A quad whose second corner repeats, then a quad with all four corners on a line.
  const Mesh m = load_mesh(write_file(dir / "flat.obj",
                                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\n"
                                      "f 1 2 2 3\nf 1 2 4 5\n"));
  CHECK(m.triangles.size() == 4);
  CHECK(total_area(m) == doctest::Approx(0.5));
  CHECK(warnings.has("flat.obj: 3 triangle(s) of faces with more than 3 corners have no area"));
  CHECK(warnings.has("first in face 0"));
}

TEST_CASE("mesh polygons: harmless oddities load with a warning, broken ones stay errors") {
  test::TempDir dir("sensorcl-mesh-polygons");
  const std::string vertex_lines = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string body = "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  {
    Warnings warnings;
    const Mesh m = load_mesh(
        write_file(dir / "blender.ply", "ply\nformat ascii 1.0\nCreated by Blender3D\nComment by hand\n" + vertex_lines + body));
    CHECK(m.triangles.size() == 1);
    CHECK(warnings.has("blender.ply: line 3: PLY header line starting with 'Created' is no declaration"));
    CHECK(warnings.has("blender.ply: line 4: PLY header line starting with 'Comment' is no declaration"));
  }
  {
    Warnings warnings;
    const Mesh m = load_mesh(write_file(dir / "empty_usemtl.obj",
                                        "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\nusemtl\nf 3 2 1\n"));
    CHECK(warnings.has("empty_usemtl.obj: line 6: usemtl without a material name"));
    REQUIRE(m.face_materials.size() == 2);
    CHECK(m.materials[m.face_materials[0]].name == "red");
    CHECK(m.materials[m.face_materials[1]].name == "default");
  }
  // A misspelt property line would shift every value after it: still an error, with the line.
  const auto misspelt = write_file(dir / "misspelt.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                                         "property float y\npropety float z\n" + body);
  CHECK_THROWS_WITH_AS(load_mesh(misspelt), doctest::Contains("line 6: unexpected PLY header line starting with 'propety'"),
                       Error);
  const auto capital = write_file(dir / "capital.ply", "ply\nformat ascii 1.0\nElement vertex 3\n" + vertex_lines + body);
  CHECK_THROWS_WITH_AS(load_mesh(capital), doctest::Contains("line 3: unexpected PLY header line starting with 'Element'"),
                       Error);
  // Out-of-range corners, truncation and NaN vertices stay errors naming the file and line.
  const auto range = write_file(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3 1 9\n");
  CHECK_THROWS_WITH_AS(load_mesh(range), doctest::Contains("line 4: face refers to vertex 9"), Error);
  const auto off_range = write_file(dir / "range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2 3\n");
  CHECK_THROWS_WITH_AS(load_mesh(off_range), doctest::Contains("line 6: face 0 refers to vertex 3"), Error);
  const auto nan = write_file(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  CHECK_THROWS_WITH_AS(load_mesh(nan), doctest::Contains("line 2: vertex coordinate 'nan' is not finite"), Error);
  try {
    load_mesh(range);
  } catch (const Error& e) {
    CHECK(e.where() == range.string());
  }
}

TEST_CASE("mesh polygons: PLY texture coordinates under u v, s t and texture_u texture_v, with vertex colours") {
  test::TempDir dir("sensorcl-mesh-polygons");
  for (const std::string names : {"u v", "s t", "texture_u texture_v"}) {
    CAPTURE(names);
    const std::string u = names.substr(0, names.find(' ')), v = names.substr(names.find(' ') + 1);
    const std::string text =
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
        "property float " + u + "\nproperty float " + v +
        "\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0 0 0 255 0 0\n1 0 0 1 0 0 255 0\n1 1 0 1 1 0 0 255\n0 1 0 0 1 51 102 153\n4 0 1 2 3\n";
    const Mesh m = load_mesh(write_file(dir / "uv.ply", text));
    REQUIRE(m.triangles.size() == 2);
    REQUIRE(m.texcoords.size() == 2);
    // Each corner's (u, v) is its vertex's (x, y) here.
    for (size_t t = 0; t < 2; ++t)
      for (size_t c = 0; c < 3; ++c) CHECK(m.texcoords[t][c] == m.positions[m.triangles[t][c]].head<2>());
    REQUIRE(m.colors.size() == 4);
    CHECK(m.colors[1] == Eigen::Vector3f(0, 1, 0));
    CHECK(m.colors[3] == Eigen::Vector3f(51 / 255.f, 102 / 255.f, 153 / 255.f));
  }
  // Binary: float32 u v read too (OpenMesh's binary reader reads no other type for them).
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float texture_u\nproperty float texture_v\nelement face 1\nproperty list uchar int vertex_indices\n"
      "end_header\n";
  const float values[3][5] = {{0, 0, 0, 0.25f, 0.5f}, {1, 0, 0, 0.75f, 0.5f}, {0, 1, 0, 0.25f, 1}};
  binary.append(reinterpret_cast<const char*>(values), sizeof values);
  const int32_t face[3] = {0, 1, 2};
  binary += char(3);
  binary.append(reinterpret_cast<const char*>(face), sizeof face);
  const Mesh m = load_mesh(write_file(dir / "uv_binary.ply", binary));
  REQUIRE(m.texcoords.size() == 1);
  CHECK(m.texcoords[0][1] == Eigen::Vector2f(0.75f, 0.5f));
  CHECK(m.texcoords[0][2] == Eigen::Vector2f(0.25f, 1));
}

TEST_CASE("mesh polygons: OFF ST texture coordinates land on the right corners, with and without colours") {
  test::TempDir dir("sensorcl-mesh-polygons");
  // (u, v) = (x, y) / 2 at every vertex; the second file has an RGB colour before them
  // (Geomview's order: position, normal, colour, texture coordinates).
  for (const std::string header : {"STOFF", "STCOFF"}) {
    CAPTURE(header);
    const std::string colour = header == "STCOFF" ? " 0.5 0.25 1" : "";
    const std::string text = header + "\n4 1 0\n0 0 0" + colour + " 0 0\n2 0 0" + colour + " 1 0\n2 2 0" + colour +
                             " 1 1\n0 2 0" + colour + " 0 1\n4 0 1 2 3\n";
    const Mesh m = load_mesh(write_file(dir / "st.off", text));
    REQUIRE(m.triangles.size() == 2);
    REQUIRE(m.texcoords.size() == 2);
    for (size_t t = 0; t < 2; ++t)
      for (size_t c = 0; c < 3; ++c) CHECK(m.texcoords[t][c] == m.positions[m.triangles[t][c]].head<2>() / 2);
    if (header == "STCOFF") {
      REQUIRE(m.colors.size() == 4);
      CHECK(m.colors[2].isApprox(Eigen::Vector3f(0.5f, 0.25f, 1)));
    }
  }
}

TEST_CASE("mesh polygons: OBJ vertex colours (v x y z r g b) on a concave face") {
  test::TempDir dir("sensorcl-mesh-polygons");
  const Mesh m = load_mesh(write_file(dir / "coloured.obj", prefixed(kLVertices, "v ").replace(0, 7, "v 2 1 0 0.5 0.25 1") +
                                                                "f 1 2 3 4 5 6\n"));
  check_l(m);
  CHECK(m.colors.empty());  // only the first vertex has a colour: dropped, as before
  std::string all;
  for (const char* line : {"v 2 1 0 1 0 0", "v 1 1 0 0 1 0", "v 1 2 0 0 0 1", "v 0 2 0 1 1 0", "v 0 0 0 0 1 1",
                                  "v 2 0 0 0.5 0.25 0.125"})
    all += std::string(line) + "\n";
  const Mesh c = load_mesh(write_file(dir / "all.obj", all + "f 1 2 3 4 5 6\n"));
  check_l(c);
  REQUIRE(c.colors.size() == 6);
  CHECK(c.colors[0] == Eigen::Vector3f(1, 0, 0));
  CHECK(c.colors[5] == Eigen::Vector3f(0.5f, 0.25f, 0.125f));
}
