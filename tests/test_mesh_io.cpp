// Mesh file I/O. Every file is written here, byte by byte, into a temporary directory and
// loaded back; positions and index triples are compared exactly with what was written. The
// non-manifold cases show that no face is lost on the way through OpenMesh's readers, and
// each error case checks that the reason reaches the message and the path reaches where().
#include <doctest/doctest.h>

#include <array>
#include <atomic>
#include <bit>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/scene/mesh_io.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

using Tri = std::array<uint32_t, 3>;
using Facet = std::array<Eigen::Vector3f, 3>;

// A fresh directory per test case, removed afterwards.
class TempDir {
public:
  TempDir() {
    std::random_device random;
    path_ = fs::temp_directory_path() /
            ("sensorcl-mesh-io-" + std::to_string(random()) + "-" + std::to_string(random()));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  fs::path operator/(const std::string& name) const { return path_ / name; }

private:
  fs::path path_;
};

fs::path write_file(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  REQUIRE(out.good());
  return path;
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Shortest text that reads back as the same float.
std::string num(float v) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, result.ptr);
}

std::string vec(const Eigen::Vector3f& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

// Little-endian binary records.
struct Bytes {
  std::string s;
  Bytes& u8(uint8_t v) {
    s.push_back(static_cast<char>(v));
    return *this;
  }
  Bytes& u32(uint32_t v) {
    for (int i = 0; i < 4; ++i) u8(static_cast<uint8_t>(v >> (8 * i)));
    return *this;
  }
  Bytes& u32_be(uint32_t v) {
    for (int i = 3; i >= 0; --i) u8(static_cast<uint8_t>(v >> (8 * i)));
    return *this;
  }
  Bytes& i32(int32_t v) { return u32(static_cast<uint32_t>(v)); }
  Bytes& f32(float v) { return u32(std::bit_cast<uint32_t>(v)); }
  Bytes& f32_be(float v) { return u32_be(std::bit_cast<uint32_t>(v)); }
  Bytes& vec(const Eigen::Vector3f& v) { return f32(v.x()).f32(v.y()).f32(v.z()); }
  Bytes& text(const std::string& t) {
    s += t;
    return *this;
  }
};

std::string tris_text(const std::vector<Tri>& tris) {
  std::string out;
  for (const Tri& t : tris) {
    // Appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on "(" + std::to_string(...).
    out += '(';
    for (size_t c = 0; c < 3; ++c) {
      if (c > 0) out += ',';
      out += std::to_string(t[c]);
    }
    out += ')';
  }
  return out;
}

void check_positions(const Mesh& m, const std::vector<Eigen::Vector3f>& expected) {
  REQUIRE(m.positions.size() == expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    CAPTURE(i);
    CHECK(vec(m.positions[i]) == vec(expected[i]));
    CHECK(m.positions[i] == expected[i]);
  }
}

void check_triangles(const Mesh& m, const std::vector<Tri>& expected) {
  CHECK(tris_text(m.triangles) == tris_text(expected));
}

// STL has no shared vertices: compare every facet's corners instead of indices.
void check_facets(const Mesh& m, const std::vector<Facet>& expected) {
  REQUIRE(m.triangles.size() == expected.size());
  for (size_t f = 0; f < expected.size(); ++f)
    for (size_t c = 0; c < 3; ++c) {
      CAPTURE(f);
      CAPTURE(c);
      const Eigen::Vector3f& got = m.positions[m.triangles[f][c]];
      CAPTURE(vec(got));
      CAPTURE(vec(expected[f][c]));
      CHECK(got == expected[f][c]);  // == on purpose: merged corners turn -0 into 0
    }
}

// The load must throw sensorcl::Error naming the file, with `reason` in the message.
void check_load_error(const fs::path& path, const std::string& reason) {
  CAPTURE(path);
  CAPTURE(reason);
  CHECK_THROWS_AS(load_mesh(path), sensorcl::Error);
  try {
    load_mesh(path);
  } catch (const sensorcl::Error& e) {
    CHECK(e.where() == path.string());
    CHECK_MESSAGE(e.reason().find(reason) != std::string::npos, e.what());
  }
}

// --- The non-manifold test mesh --------------------------------------------------------
// Edge 0-1 is shared by three faces (0, 1, 2), face 3 duplicates face 0, face 4 runs along
// edge 1->2 in the same direction as face 0 (inconsistent orientation) and face 5 is face 0
// reversed. A halfedge mesh refuses faces 1, 2 (or 3), 4 or 5; all six must survive.
struct TestMesh {
  std::vector<Eigen::Vector3f> positions;
  std::vector<Tri> triangles;
};

TestMesh nonmanifold() {
  return {{{0.f, 0.f, 0.f},
           {1.f, 0.f, 0.f},
           {0.f, 1.f, 0.f},
           {0.f, -1.f, 0.f},
           {0.25f, 0.f, 1.5f},
           {1.f, 1.f, -0.75f}},
          {{0, 1, 2}, {0, 1, 3}, {0, 1, 4}, {0, 1, 2}, {1, 2, 5}, {2, 1, 0}}};
}

std::vector<Facet> facets_of(const TestMesh& m) {
  std::vector<Facet> out;
  for (const Tri& t : m.triangles)
    out.push_back({m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]});
  return out;
}

std::string obj_text(const TestMesh& m) {
  std::string s = "# test\n";
  for (const auto& p : m.positions) s += "v " + vec(p) + "\n";
  for (const Tri& t : m.triangles)
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " +
         std::to_string(t[2] + 1) + "\n";
  return s;
}

std::string off_text(const TestMesh& m) {
  std::string s = "OFF\n" + std::to_string(m.positions.size()) + " " +
                  std::to_string(m.triangles.size()) + " 0\n";
  for (const auto& p : m.positions) s += vec(p) + "\n";
  for (const Tri& t : m.triangles)
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
         "\n";
  return s;
}

std::string ply_header(const std::string& format, size_t vertices, size_t faces) {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
         std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
}

std::string ply_ascii(const TestMesh& m) {
  std::string s = ply_header("ascii", m.positions.size(), m.triangles.size());
  for (const auto& p : m.positions) s += vec(p) + "\n";
  for (const Tri& t : m.triangles)
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
         "\n";
  return s;
}

std::string ply_binary(const TestMesh& m) {
  Bytes b;
  b.text(ply_header("binary_little_endian", m.positions.size(), m.triangles.size()));
  for (const auto& p : m.positions) b.vec(p);
  for (const Tri& t : m.triangles) b.u8(3).u32(t[0]).u32(t[1]).u32(t[2]);
  return b.s;
}

std::string stl_ascii(const std::vector<Facet>& facets) {
  std::string s = "solid test\n";
  for (const Facet& f : facets) {
    s += "  facet normal 0 0 1\n    outer loop\n";
    for (const auto& v : f) s += "      vertex " + vec(v) + "\n";
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid test\n";
}

// The header starts with "solid" on purpose: binary STL is recognised by its size.
std::string stl_binary(const std::vector<Facet>& facets) {
  Bytes b;
  b.text(std::string("solid but binary").append(64, ' '));
  b.u32(static_cast<uint32_t>(facets.size()));
  for (const Facet& f : facets) {
    b.f32(0.f).f32(0.f).f32(1.f);
    for (const auto& v : f) b.vec(v);
    b.u8(0).u8(0);
  }
  return b.s;
}

}  // namespace

// --- Formats ---------------------------------------------------------------------------

TEST_CASE("mesh io: OBJ convex polygons are fan-triangulated in file order") {
  TempDir dir;
  const auto path = write_file(dir / "quad.obj",
                               "# a quad, a triangle, a relative-index triangle, a pentagon\n"
                               "o thing\n"
                               "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 0.5 1\n"
                               "vt 0 0\n"
                               "f 1 2 3 4\n"
                               "f 1/1 2/1 5/1\n"
                               "f -1 -3 -4\n"
                               "f 1 2 3 4 5\n");
  const Mesh m = load_mesh(path);
  check_positions(m, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 1}});
  // The pentagon is bent (its fifth corner is 1 above the square), and convex seen along its
  // best-fit normal: its triangulation is the fan.
  check_triangles(m, {{0, 1, 2}, {0, 2, 3}, {0, 1, 4}, {4, 2, 1}, {0, 1, 2}, {0, 2, 3}, {0, 3, 4}});
  CHECK(m.normals.empty());
  CHECK(m.colors.empty());
  CHECK(m.face_materials.empty());
  CHECK(m.materials.size() == 1);
}

TEST_CASE("mesh io: OBJ keeps vertex colours and normals") {
  TempDir dir;
  const auto path =
      write_file(dir / "coloured.obj",
                 "v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nv 0 0 1 0.5 0.25 0.125\n"
                 "vn 0 0 1\nvn 1 0 0\n"
                 "f 1//1 2//1 3//1\n"
                 "f 4//2 2//1 1//1\n");
  const Mesh m = load_mesh(path);
  check_triangles(m, {{0, 1, 2}, {3, 1, 0}});
  REQUIRE(m.colors.size() == 4);
  CHECK(m.colors[0] == Eigen::Vector3f(1, 0, 0));
  CHECK(m.colors[1] == Eigen::Vector3f(0, 1, 0));
  CHECK(m.colors[2] == Eigen::Vector3f(0, 0, 1));
  CHECK(m.colors[3] == Eigen::Vector3f(0.5f, 0.25f, 0.125f));
  REQUIRE(m.normals.size() == 4);
  for (int i = 0; i < 3; ++i) CHECK(m.normals[i] == Eigen::Vector3f(0, 0, 1));
  CHECK(m.normals[3] == Eigen::Vector3f(1, 0, 0));
}

TEST_CASE("mesh io: OBJ extension is case-insensitive and a missing mtllib is harmless") {
  TempDir dir;
  const auto path = write_file(
      dir / "UPPER.OBJ", "mtllib nowhere.mtl\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const Mesh m = load_mesh(path);
  check_triangles(m, {{0, 1, 2}});
}

TEST_CASE("mesh io: ASCII PLY keeps colours and normals") {
  TempDir dir;
  const auto path =
      write_file(dir / "a.ply",
                 "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info some words\r\n"
                 "element vertex 4\r\n"
                 "property float x\r\nproperty float y\r\nproperty float z\r\n"
                 "property float nx\r\nproperty float ny\r\nproperty float nz\r\n"
                 "property uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
                 "property float quality\r\n"
                 "element face 2\r\nproperty list uchar int vertex_indices\r\n"
                 "property uchar red\r\n"
                 "element edge 1\r\nproperty list uchar int vertex_indices\r\n"
                 "comment right before the end\r\n"
                 "end_header\r\n"
                 "0 0 0 0 0 1 255 0 0 0.5\r\n"
                 "1 0 0 0 1 0 0 255 0 nan\r\n"
                 "1 1 0 1 0 0 0 0 255 1\r\n"
                 "0 1 -2.5 0 0 -1 51 102 153 1\r\n"
                 "4 0 1 2 3 7\r\n"
                 "3 3 2 1 9\r\n"
                 "2 0 1\r\n");
  const Mesh m = load_mesh(path);
  check_positions(m, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, -2.5f}});
  check_triangles(m, {{0, 1, 2}, {0, 2, 3}, {3, 2, 1}});
  REQUIRE(m.normals.size() == 4);
  CHECK(m.normals[0] == Eigen::Vector3f(0, 0, 1));
  CHECK(m.normals[1] == Eigen::Vector3f(0, 1, 0));
  CHECK(m.normals[2] == Eigen::Vector3f(1, 0, 0));
  CHECK(m.normals[3] == Eigen::Vector3f(0, 0, -1));
  REQUIRE(m.colors.size() == 4);
  CHECK(m.colors[0] == Eigen::Vector3f(1, 0, 0));
  CHECK(m.colors[1] == Eigen::Vector3f(0, 1, 0));
  CHECK(m.colors[2] == Eigen::Vector3f(0, 0, 1));
  CHECK(m.colors[3] == Eigen::Vector3f(51 / 255.f, 102 / 255.f, 153 / 255.f));
}

// The comment right before end_header is where OpenMesh 9's binary PLY reader loses a byte.
TEST_CASE("mesh io: binary little-endian PLY keeps colours and normals") {
  TempDir dir;
  const std::vector<Eigen::Vector3f> p = {
      {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, -1}};
  const std::vector<Eigen::Vector3f> n = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0, 0, -1}, {1, 1, 1}};
  const uint8_t c[5][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}, {0, 0, 0}};
  Bytes b;
  b.text(
      "ply\nformat binary_little_endian 1.0\nelement vertex 5\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property double quality\n"
      "property float nx\nproperty float ny\nproperty float nz\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 4\nproperty list uchar int vertex_indices\n"
      "comment this line used to shift the data by one byte\nend_header\n");
  for (int i = 0; i < 5; ++i) {
    b.vec(p[i]).f32(0.f).f32(0.f);  // the double
    b.vec(n[i]).u8(c[i][0]).u8(c[i][1]).u8(c[i][2]);
  }
  b.u8(4).i32(0).i32(1).i32(2).i32(3);
  b.u8(3).i32(4).i32(1).i32(0);
  b.u8(5).i32(0).i32(1).i32(2).i32(3).i32(4);
  b.u8(3).i32(2).i32(2).i32(2);  // degenerate, kept
  const Mesh m = load_mesh(write_file(dir / "b.ply", b.s));
  check_positions(m, p);
  check_triangles(m, {{0, 1, 2}, {0, 2, 3}, {4, 1, 0}, {0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {2, 2, 2}});
  REQUIRE(m.normals.size() == 5);
  REQUIRE(m.colors.size() == 5);
  for (size_t i = 0; i < 5; ++i) {
    CAPTURE(i);
    CHECK(m.normals[i] == n[i]);
    CHECK(m.colors[i] == Eigen::Vector3f(c[i][0], c[i][1], c[i][2]) / 255.f);
  }
}

TEST_CASE("mesh io: binary big-endian PLY") {
  TempDir dir;
  Bytes b;
  b.text(
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar uint vertex_indices\nend_header\n");
  const std::vector<Eigen::Vector3f> p = {{0.5f, -2, 3}, {1, 0, 0}, {0, 1, 1e-3f}};
  for (const auto& v : p) b.f32_be(v.x()).f32_be(v.y()).f32_be(v.z());
  b.u8(3).u32_be(2).u32_be(0).u32_be(1);
  const Mesh m = load_mesh(write_file(dir / "be.ply", b.s));
  check_positions(m, p);
  check_triangles(m, {{2, 0, 1}});
}

TEST_CASE("mesh io: ASCII STL keeps every facet, duplicate and degenerate ones included") {
  TempDir dir;
  const Eigen::Vector3f a(0, 0, 0), b(1, 0, 0), c(0, 1, 0), d(0, 0, 1);
  const std::vector<Facet> facets = {{a, b, c}, {a, b, c}, {a, c, d},
                                     {a, a, d}, {d, c, a}, {b, b, b}};
  const Mesh m = load_mesh(write_file(dir / "a.stl", stl_ascii(facets)));
  check_facets(m, facets);
  CHECK(m.triangles[0] == m.triangles[1]);  // OpenMesh merged the corners, both faces stay
  CHECK(m.normals.empty());
  CHECK(m.colors.empty());
}

TEST_CASE("mesh io: binary STL keeps every facet, duplicate and degenerate ones included") {
  TempDir dir;
  const Eigen::Vector3f a(0, 0, 0), b(1, 0, 0), c(0, 1, 0), d(0, 0, 1), z(-0.f, 0, 0);
  const std::vector<Facet> facets = {{a, b, c}, {a, b, c}, {b, b, d},
                                     {a, c, d}, {c, b, a}, {z, b, d}};
  const std::string bytes = stl_binary(facets);
  CHECK(bytes.size() == 84 + 50 * facets.size());
  const Mesh m = load_mesh(write_file(dir / "b.stl", bytes));
  check_facets(m, facets);
  CHECK(m.triangles[0] == m.triangles[1]);
}

TEST_CASE("mesh io: OFF with a quad and a triangle") {
  TempDir dir;
  const auto path = write_file(
      dir / "q.off",
      "OFF\n5 3 0\n\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 2\n4 0 1 2 3\n3 4 3 2\n3 0 1 1\n");
  const Mesh m = load_mesh(path);
  check_positions(m, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0.5f, 0.5f, 2}});
  check_triangles(m, {{0, 1, 2}, {0, 2, 3}, {4, 3, 2}, {0, 1, 1}});  // degenerate face kept
  CHECK(m.colors.empty());
}

TEST_CASE("mesh io: COFF vertex colours and NOFF normals") {
  TempDir dir;
  const Mesh c = load_mesh(write_file(dir / "c.off",
                                      "COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n"
                                      "0 1 0 0 0 255 255\n3 0 1 2 10 20 30\n"));
  check_triangles(c, {{0, 1, 2}});
  REQUIRE(c.colors.size() == 3);
  CHECK(c.colors[0] == Eigen::Vector3f(1, 0, 0));
  CHECK(c.colors[2] == Eigen::Vector3f(0, 0, 1));
  const Mesh n = load_mesh(
      write_file(dir / "n.off", "NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 1 0\n0 1 0 1 0 0\n3 0 1 2\n"));
  REQUIRE(n.normals.size() == 3);
  CHECK(n.normals[1] == Eigen::Vector3f(0, 1, 0));
}

TEST_CASE(
    "mesh io: non-manifold, duplicate and inconsistently oriented faces survive every format") {
  TempDir dir;
  const TestMesh t = nonmanifold();
  const std::vector<std::pair<std::string, std::string>> indexed = {
      {"nm.obj", obj_text(t)},
      {"nm_ascii.ply", ply_ascii(t)},
      {"nm_binary.ply", ply_binary(t)},
      {"nm.off", off_text(t)}};
  for (const auto& file : indexed) {  // no structured bindings: CAPTURE needs a capturable name
    const std::string& name = file.first;
    CAPTURE(name);
    const Mesh m = load_mesh(write_file(dir / name, file.second));
    check_positions(m, t.positions);
    check_triangles(m, t.triangles);
  }
  const std::vector<std::pair<std::string, std::string>> stl = {
      {"nm_ascii.stl", stl_ascii(facets_of(t))}, {"nm_binary.stl", stl_binary(facets_of(t))}};
  for (const auto& file : stl) {
    const std::string& name = file.first;
    CAPTURE(name);
    const Mesh m = load_mesh(write_file(dir / name, file.second));
    check_facets(m, facets_of(t));
    CHECK(m.positions.size() == t.positions.size());  // STL corners merged back to 6 vertices
  }
}

// --- Writing ---------------------------------------------------------------------------

TEST_CASE("mesh io: write_ply round trip") {
  TempDir dir;
  const TestMesh t = nonmanifold();
  Mesh mesh;
  mesh.positions = t.positions;
  mesh.triangles = t.triangles;
  SUBCASE("positions and triangles only") {
    const auto path = dir / "plain.ply";
    write_ply(mesh, path);
    const Mesh back = load_mesh(path);
    check_positions(back, mesh.positions);
    check_triangles(back, mesh.triangles);
    CHECK(back.colors.empty());
    CHECK(back.normals.empty());
  }
  SUBCASE("with colours and normals") {
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
      mesh.colors.push_back(Eigen::Vector3f(float(i * 40), float(255 - i * 7), 128.f) / 255.f);
      mesh.normals.push_back(Eigen::Vector3f(float(i), -0.5f, 1.f).normalized());
    }
    const auto path = dir / "coloured.ply";
    write_ply(mesh, path);
    const Mesh back = load_mesh(path);
    check_positions(back, mesh.positions);
    check_triangles(back, mesh.triangles);
    REQUIRE(back.colors.size() == mesh.colors.size());
    REQUIRE(back.normals.size() == mesh.normals.size());
    for (size_t i = 0; i < mesh.colors.size(); ++i) {
      CAPTURE(i);
      CHECK(back.colors[i] == mesh.colors[i]);
      CHECK(back.normals[i] == mesh.normals[i]);
    }
  }
}

TEST_CASE("mesh io: write_ply writes the documented binary layout") {
  TempDir dir;
  Mesh mesh;
  mesh.positions = {{1.5f, -2, 0.25f}, {0, 1, 0}, {0, 0, 1}};
  mesh.triangles = {{2, 0, 1}};
  mesh.colors = {{1, 0, 0.5f}, {2, -1, 0}, {0, 0, 0}};  // out of range: clamped
  const auto path = dir / "layout.ply";
  write_ply(mesh, path);
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment written by SensorCL\nelement vertex 3\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  Bytes body;
  body.vec(mesh.positions[0]).u8(255).u8(0).u8(128);
  body.vec(mesh.positions[1]).u8(255).u8(0).u8(0);
  body.vec(mesh.positions[2]).u8(0).u8(0).u8(0);
  body.u8(3).i32(2).i32(0).i32(1);
  CHECK(read_bytes(path) == header + body.s);
}

TEST_CASE("mesh io: write_ply errors") {
  TempDir dir;
  Mesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}};
  const auto missing_dir = dir / "no" / "such" / "dir.ply";
  CHECK_THROWS_AS(write_ply(mesh, missing_dir), sensorcl::Error);
  Mesh broken = mesh;
  broken.triangles = {{0, 1, 3}};
  CHECK_THROWS_AS(write_ply(broken, dir / "broken.ply"), sensorcl::Error);
  CHECK_FALSE(fs::exists(dir / "broken.ply"));
}

// --- Errors ----------------------------------------------------------------------------

TEST_CASE("mesh io: missing file and unsupported extension") {
  TempDir dir;
  check_load_error(dir / "nothing.obj", "not found");
  check_load_error(write_file(dir / "cloud.xyz", "0 0 0\n"), "unsupported mesh format");
  check_load_error(write_file(dir / "noext", "v 0 0 0\n"), "unsupported mesh format");
  check_load_error(write_file(dir / "model.om", "x"), "unsupported mesh format");
  fs::create_directories(dir / "folder.obj");
  check_load_error(dir / "folder.obj", "not a regular file");
}

TEST_CASE("mesh io: truncated files are rejected, not padded") {
  TempDir dir;
  const TestMesh t = nonmanifold();
  // OpenMesh fills the missing faces of a truncated ASCII PLY or OFF with copies of the last.
  const std::string ascii = ply_ascii(t);
  check_load_error(write_file(dir / "cut_ascii.ply", ascii.substr(0, ascii.size() - 8)),
                   "truncated");
  const std::string binary = ply_binary(t);
  check_load_error(write_file(dir / "cut_binary.ply", binary.substr(0, binary.size() - 3)),
                   "truncated");
  check_load_error(write_file(dir / "cut_vertices.ply", binary.substr(0, binary.size() - 90)),
                   "truncated");
  // OpenMesh's header parser loops forever without end_header.
  check_load_error(write_file(dir / "no_end.ply", "ply\nformat ascii 1.0\nelement vertex 3\n"),
                   "end_header");
  check_load_error(write_file(dir / "empty.ply", ""), "not a PLY file");
  // A list count of 4 billion makes OpenMesh allocate until bad_alloc.
  Bytes huge;
  huge.text(
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n");
  for (int i = 0; i < 9; ++i) huge.f32(0.f);
  huge.u32(0xFFFFFFF0u).u32(0).u32(1).u32(2);
  check_load_error(write_file(dir / "huge_count.ply", huge.s), "truncated");
  const std::string off = off_text(t);
  check_load_error(write_file(dir / "cut.off", off.substr(0, off.size() - 8)), "truncated");
  check_load_error(write_file(dir / "cut_vertices.off", "OFF\n5 1 0\n0 0 0\n1 0 0\n"), "truncated");
  // A binary STL that lost bytes is no longer 84 + 50 n long: OpenMesh reads it as an empty ASCII
  // STL.
  const std::string stl = stl_binary(facets_of(t));
  check_load_error(write_file(dir / "cut_binary.stl", stl.substr(0, stl.size() - 20)), "84 + 50");
  const std::string stla = stl_ascii(facets_of(t));
  check_load_error(write_file(dir / "cut_ascii.stl",
                              stla.substr(0, stla.rfind('\n', stla.find("vertex", 300)) + 1)),
                   "truncated");
  check_load_error(write_file(dir / "cut.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2"),
                   "needs at least 3");
}

TEST_CASE("mesh io: malformed files are rejected with the reason") {
  TempDir dir;
  // OpenMesh ignores unparsable face entries and drops faces that repeat a vertex.
  check_load_error(write_file(dir / "token.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 x 4\n"),
                   "malformed face vertex");
  check_load_error(write_file(dir / "short.obj", "v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
                   "three coordinates");
  check_load_error(write_file(dir / "word.obj", "v 0 0 zero\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"),
                   "malformed vertex coordinate");
  check_load_error(write_file(dir / "number.ply",
                              ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0.5.5\n3 0 1 2\n"),
                   "malformed number");
  check_load_error(write_file(dir / "noface.ply",
                              "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                              "property float y\nproperty float z\nend_header\n0 0 0\n"),
                   "no face element");
  check_load_error(
      write_file(dir / "format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"),
      "unsupported PLY format");
  check_load_error(
      write_file(dir / "texcoord_list.ply",
                 "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                 "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                 "property list uchar float texcoord\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
                 "3 0 1 2 6 0 0 1 0 0 1\n"),
      "not supported by OpenMesh");
  Bytes doubles;
  doubles.text(
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double "
      "y\n"
      "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
  for (int i = 0; i < 9; ++i) doubles.u32(0).u32(0);
  doubles.u8(3).i32(0).i32(1).i32(2);
  check_load_error(write_file(dir / "doubles.ply", doubles.s), "only reads float32");
  // Plain OFF with face colours: OpenMesh would read the colours as the next face.
  check_load_error(write_file(dir / "facecolour.off",
                              "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
                              "3 0 1 2 255 0 0\n3 0 2 3 0 255 0\n"),
                   "COFF");
  check_load_error(
      write_file(dir / "comment.off", "OFF\n# made by hand\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
      "comments");
  check_load_error(write_file(dir / "inline.off", "OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                   "only the keyword");
  check_load_error(write_file(dir / "binary.off", "OFF BINARY\n"), "binary OFF");
  check_load_error(
      write_file(dir / "colours.off",
                 "COFF\n3 1 0\n0 0 0 1 2 3 4 5 6 7\n1 0 0 1 2 3\n0 1 0 1 2 3\n3 0 1 2\n"),
      "colour values");
  check_load_error(write_file(dir / "notoff.off", "hello\n"), "not an OFF file");
  check_load_error(write_file(dir / "garbage.stl",
                              "this is not a mesh at all, just a long enough line of text "
                              "to pass the eighty-four byte header size check\n"),
                   "not an STL file");
  check_load_error(
      write_file(dir / "outer.stl",
                 "solid outer_wall\n" + stl_ascii(facets_of(nonmanifold())).substr(11)),
      "mentions 'outer'");
}

TEST_CASE("mesh io: non-finite vertices are rejected in every format") {
  TempDir dir;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  // OpenMesh's OBJ reader skips a "nan" vertex and shifts every later index.
  check_load_error(write_file(dir / "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\n"),
                   "not finite");
  check_load_error(write_file(dir / "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1e39 0\nf 1 2 3\n"),
                   "not finite");
  check_load_error(write_file(dir / "nan_ascii.ply",
                              ply_header("ascii", 3, 1) + "0 0 0\n1 inf 0\n0 1 0\n3 0 1 2\n"),
                   "not finite");
  Bytes b;
  b.text(ply_header("binary_little_endian", 3, 1))
      .vec({0, 0, 0})
      .f32(nan)
      .f32(0)
      .f32(0)
      .vec({0, 1, 0});
  b.u8(3).i32(0).i32(1).i32(2);
  check_load_error(write_file(dir / "nan_binary.ply", b.s), "not finite");
  check_load_error(write_file(dir / "nan.off", "OFF\n3 1 0\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"),
                   "not finite");
  const Eigen::Vector3f o(0, 0, 0), x(1, 0, 0), bad(0, inf, 0);
  check_load_error(write_file(dir / "nan_ascii.stl",
                              "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                              "vertex NaN 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n"),
                   "not finite");
  check_load_error(write_file(dir / "inf_binary.stl", stl_binary({{o, x, bad}})), "not finite");
}

TEST_CASE("mesh io: out-of-range face indices are rejected") {
  TempDir dir;
  check_load_error(write_file(dir / "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n"),
                   "line 5: face refers to vertex 9 but the file has 3 vertices");
  check_load_error(write_file(dir / "zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"),
                   "malformed face vertex");
  check_load_error(write_file(dir / "relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"),
                   "line 4: face vertex '-4' refers to a vertex before the first");
  check_load_error(write_file(dir / "range_ascii.ply",
                              ply_header("ascii", 3, 1) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                   "refers to vertex 3");
  Bytes b;
  b.text(ply_header("binary_little_endian", 3, 1)).vec({0, 0, 0}).vec({1, 0, 0}).vec({0, 1, 0});
  b.u8(3).i32(0).i32(-1).i32(2);
  check_load_error(write_file(dir / "range_binary.ply", b.s), "refers to vertex -1");
  check_load_error(write_file(dir / "range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 4\n"),
                   "refers to vertex 4");
}

TEST_CASE("mesh io: meshes without faces are rejected") {
  TempDir dir;
  check_load_error(write_file(dir / "cloud.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "no faces");
  check_load_error(
      write_file(dir / "cloud.ply", ply_header("ascii", 3, 0) + "0 0 0\n1 0 0\n0 1 0\n"),
      "no faces");
  check_load_error(write_file(dir / "cloud.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n"), "no faces");
  check_load_error(write_file(dir / "empty_ascii.stl", "solid nothing\nendsolid nothing\n"),
                   "no faces");
  check_load_error(write_file(dir / "empty_binary.stl", stl_binary({})), "no faces");
  check_load_error(write_file(dir / "empty.obj", ""), "no faces");
}

TEST_CASE("mesh io: malformed OFF colour and texture values are rejected with the line") {
  TempDir dir;
  const std::string verts_before = "COFF\n3 1 0\n0 0 0 255 0 0 255\n";
  for (const std::string bad : {"1 0 0 25F 0 0 255", "1 0 0 x 0 0 255", "1 0 0 0 nan 0 255", "1 0 0 0 0"}) {
    CAPTURE(bad);
    check_load_error(write_file(dir / "c.off", verts_before + bad + "\n0 1 0 0 0 255 255\n3 0 1 2\n"), "line 4: ");
  }
  // A face colour too.
  check_load_error(write_file(dir / "f.off", "COFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 10 2O 30\n"),
                   "line 6: face 0 has a malformed colour or texture value '2O'");
  // ST OFF: exactly two texture coordinates after the colour.
  check_load_error(write_file(dir / "t.off", "STCOFF\n3 1 0\n0 0 0 255 0 0 0.5\n1 0 0 0 255 0 0 1\n"
                                             "0 1 0 0 0 255 1 1\n3 0 1 2\n"),
                   "line 3: vertex 0 has 2 colour values");
  check_load_error(write_file(dir / "t1.off", "STOFF\n3 1 0\n0 0 0 0.5\n1 0 0 0 1\n0 1 0 1 1\n3 0 1 2\n"),
                   "line 3: vertex 0 has 1 texture coordinate(s)");
  check_load_error(write_file(dir / "tx.off", "STOFF\n3 1 0\n0 0 0 0.5 y\n1 0 0 0 1\n0 1 0 1 1\n3 0 1 2\n"),
                   "line 3: vertex 0 has a malformed colour or texture value 'y'");
  // Well-formed ones still load.
  const Mesh ok = load_mesh(write_file(dir / "ok.off", "STCOFF\n3 1 0\n0 0 0 255 0 0 0.5 0\n1 0 0 0 255 0 0 1\n"
                                                      "0 1 0 0 0 255 1 1\n3 0 1 2\n"));
  check_triangles(ok, {{0, 1, 2}});
  CHECK(ok.colors.size() == 3);
}

namespace {

// `ascii` as UTF-16 or UTF-32 code units (ASCII only), optionally with a byte order mark.
std::string widen(const std::string& ascii, int bytes_per_char, bool big_endian, bool bom) {
  std::string out;
  auto put = [&](uint32_t c) {
    for (int k = 0; k < bytes_per_char; ++k) {
      const int shift = 8 * (big_endian ? bytes_per_char - 1 - k : k);
      out += static_cast<char>((c >> shift) & 0xFF);
    }
  };
  if (bom) put(0xFEFF);
  for (char c : ascii) put(static_cast<unsigned char>(c));
  return out;
}

}  // namespace

TEST_CASE("mesh io: UTF-16 and UTF-32 files are named as such in every text format") {
  TempDir dir;
  const TestMesh t = nonmanifold();
  const struct {
    const char* file;
    std::string text;
  } kTexts[] = {{"m.obj", obj_text(t)}, {"m.off", off_text(t)}, {"m.ply", "ply\nformat ascii 1.0\nend_header\n"},
                {"m.stl", "solid x\nendsolid x\n"}};
  for (const auto& f : kTexts) {
    for (const auto& [bytes, big, bom, name] : {std::tuple{2, false, true, "UTF-16LE"}, {2, true, true, "UTF-16BE"},
                                                {2, false, false, "UTF-16LE"}, {2, true, false, "UTF-16BE"},
                                                {4, false, true, "UTF-32LE"}, {4, true, false, "UTF-32BE"}}) {
      CAPTURE(f.file);
      const bool with_bom = bom;  // clang before 16 cannot name a structured binding in CAPTURE's lambda
      CAPTURE(with_bom);
      check_load_error(write_file(dir / f.file, widen(f.text, bytes, big, bom)),
                       std::string("the file is ") + name + " text");
    }
  }
  // The MTL file an OBJ names.
  write_file(dir / "wide.mtl", widen("newmtl red\nKd 1 0 0\n", 2, false, true));
  const fs::path obj = write_file(dir / "uses_mtl.obj", "mtllib wide.mtl\nusemtl red\n" + obj_text(t));
  try {
    load_mesh(obj);
    FAIL("a UTF-16 MTL file was accepted");
  } catch (const Error& e) {
    CHECK(e.where() == (dir / "wide.mtl").string());
    CHECK(e.reason().find("UTF-16LE") != std::string::npos);
  }
}

TEST_CASE("mesh io: OpenMesh's console output stays off stderr and reaches the message") {
  TempDir dir;
  // OpenMesh warns about the missing material file, and rejects the bad texture coordinate.
  const auto ok = write_file(
      dir / "ok.obj", "mtllib missing.mtl\nusemtl nothing\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  const auto bad = write_file(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt a b\nf 1 2 3\n");
  // A 32-bit unsigned list count is a type OpenMesh's header parser does not know; the
  // loader hands it a header with an equivalent type.
  const auto uint_count = write_file(dir / "uint.ply",
                                     "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                     "property float y\nproperty float z\nelement face 1\n"
                                     "property list uint int vertex_indices\nend_header\n"
                                     "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  std::ostringstream captured;
  std::streambuf* const old = std::cerr.rdbuf(captured.rdbuf());
  Mesh a, b;
  std::string error;
  try {
    a = load_mesh(ok);
    b = load_mesh(uint_count);
    load_mesh(bad);
  } catch (const sensorcl::Error& e) {
    error = e.what();
  }
  std::cerr.rdbuf(old);
  CHECK(captured.str().empty());
  CHECK(a.triangles.size() == 1);
  check_triangles(b, {{0, 1, 2}});
  CHECK(error.find("rejected") != std::string::npos);
  CHECK(error.find("texture coordinate") != std::string::npos);
}

// OpenMesh's reader singletons keep per-file state; the loader serialises them.
TEST_CASE("mesh io: concurrent loads of every format") {
  TempDir dir;
  const TestMesh t = nonmanifold();
  const std::vector<fs::path> paths = {write_file(dir / "c.obj", obj_text(t)),
                                       write_file(dir / "c_ascii.ply", ply_ascii(t)),
                                       write_file(dir / "c_binary.ply", ply_binary(t)),
                                       write_file(dir / "c.off", off_text(t)),
                                       write_file(dir / "c_ascii.stl", stl_ascii(facets_of(t))),
                                       write_file(dir / "c_binary.stl", stl_binary(facets_of(t)))};
  std::atomic<int> wrong{0};
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k)
    threads.emplace_back([&] {
      for (int round = 0; round < 10; ++round)
        for (const fs::path& p : paths) try {
            const Mesh m = load_mesh(p);
            if (m.triangles.size() != t.triangles.size() ||
                m.positions.size() != t.positions.size())
              ++wrong;
          } catch (...) {
            ++wrong;
          }
    });
  for (auto& th : threads) th.join();
  CHECK(wrong == 0);
}
