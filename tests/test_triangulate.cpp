// Polygon triangulation (scene/triangulate.hpp) against analytic answers: the triangle count
// (n - 2), the polygon's area (shoelace or Newell, computed here), and rays: a ray through a
// point of the polygon must cross exactly one triangle (covered, and only once), a ray
// through a notch or a hole none. Rays are cast by a brute-force Moller-Trumbore test written
// here. A fan (0, i, i + 1) of the same polygons is the negative control: it fails these.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "sensorcl/scene/triangulate.hpp"

using namespace sensorcl;

namespace {

using Tri = std::array<uint32_t, 3>;

struct Polygon {
  std::vector<Eigen::Vector3f> positions;
  std::vector<uint32_t> corners;  // into positions; may repeat (keyholes)
};

// A polygon in the z = 0 plane from (x, y) pairs, corners 0..n-1 in order.
Polygon planar(const std::vector<std::array<float, 2>>& xy) {
  Polygon p;
  for (const auto& [x, y] : xy) p.positions.emplace_back(x, y, 0.0f);
  p.corners.resize(xy.size());
  std::iota(p.corners.begin(), p.corners.end(), 0u);
  return p;
}

Eigen::Vector3d corner(const Polygon& p, uint32_t c) { return p.positions[p.corners[c]].cast<double>(); }

double area(const Polygon& p, const Tri& t) {
  return 0.5 * (corner(p, t[1]) - corner(p, t[0])).cross(corner(p, t[2]) - corner(p, t[0])).norm();
}

double total_area(const Polygon& p, const std::vector<Tri>& tris) {
  double sum = 0;
  for (const Tri& t : tris) sum += area(p, t);
  return sum;
}

// Moller-Trumbore, double precision, both faces: does the ray o + s d (s > 0) cross t?
bool ray_hits(const Polygon& p, const Tri& t, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d a = corner(p, t[0]), e1 = corner(p, t[1]) - a, e2 = corner(p, t[2]) - a;
  const Eigen::Vector3d q = d.cross(e2);
  const double det = e1.dot(q);
  if (std::abs(det) < 1e-300) return false;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(q) / det;
  const Eigen::Vector3d r = s.cross(e1);
  const double v = d.dot(r) / det;
  return u >= 0 && v >= 0 && u + v <= 1 && e2.dot(r) / det > 0;
}

// Triangles crossed by a vertical ray down through (x, y).
int hits_at(const Polygon& p, const std::vector<Tri>& tris, double x, double y) {
  int n = 0;
  for (const Tri& t : tris) n += ray_hits(p, t, {x, y, 10.0}, {0, 0, -1}) ? 1 : 0;
  return n;
}

std::vector<Tri> fan(size_t n) {
  std::vector<Tri> out;
  for (uint32_t i = 1; i + 1 < n; ++i) out.push_back({0, i, i + 1});
  return out;
}

PolygonTriangles triangulate(const Polygon& p) { return triangulate_polygon(p.positions, p.corners); }

// Shoelace area in the x-y plane (the polygons here are simple).
double shoelace(const std::vector<std::array<float, 2>>& xy) {
  double twice = 0;
  for (size_t i = 0; i < xy.size(); ++i) {
    const auto& a = xy[i];
    const auto& b = xy[(i + 1) % xy.size()];
    twice += double(a[0]) * b[1] - double(b[0]) * a[1];
  }
  return 0.5 * twice;
}

// Crossing-number point-in-polygon, the independent reference for random polygons.
bool inside(const std::vector<std::array<float, 2>>& xy, double x, double y) {
  bool in = false;
  for (size_t i = 0, j = xy.size() - 1; i < xy.size(); j = i++) {
    const double xi = xy[i][0], yi = xy[i][1], xj = xy[j][0], yj = xy[j][1];
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) in = !in;
  }
  return in;
}

// An L: the unit notch [1, 2] x [1, 2] is cut from the square [0, 2]^2. Listed from (2, 1),
// a corner that does not see the whole L, so a fan from corner 0 covers the notch.
const std::vector<std::array<float, 2>> kL = {{2, 1}, {1, 1}, {1, 2}, {0, 2}, {0, 0}, {2, 0}};

}  // namespace

TEST_CASE("triangulate: an L-shaped (concave) face is covered exactly, its notch not at all") {
  const Polygon p = planar(kL);
  const PolygonTriangles t = triangulate(p);
  REQUIRE(t.triangles.size() == 4);
  CHECK(t.degenerate == 0);
  CHECK(t.forced == 0);
  CHECK(total_area(p, t.triangles) == doctest::Approx(3.0).epsilon(1e-12));
  for (const auto& point : std::vector<std::array<double, 2>>{{0.31, 0.67}, {1.73, 0.41}, {0.43, 1.71}, {0.83, 0.61}}) {
    const double x = point[0], y = point[1];  // not a structured binding: CAPTURE (clang < 16)
    CAPTURE(x);
    CAPTURE(y);
    CHECK(hits_at(p, t.triangles, x, y) == 1);
  }
  CHECK(hits_at(p, t.triangles, 1.5, 1.5) == 0);  // the notch
  CHECK(hits_at(p, t.triangles, 1.2, 1.7) == 0);
  // Negative control: the fan spills into the notch and covers part of the L twice.
  const std::vector<Tri> f = fan(kL.size());
  CHECK(hits_at(p, f, 1.2, 1.1) > 0);
  CHECK(total_area(p, f) > 3.0 + 0.4);
}

TEST_CASE("triangulate: a keyhole face (a hole bridged to the outline, corners repeated) leaves the hole open") {
  // Outline 0..3 anticlockwise, hole 4..7 clockwise, bridged 0 -> 4 and back: 0 and 4 repeat.
  Polygon p = planar({{0, 0}, {4, 0}, {4, 4}, {0, 4}, {1, 1}, {3, 1}, {3, 3}, {1, 3}});
  p.corners = {0, 1, 2, 3, 0, 4, 7, 6, 5, 4};
  const PolygonTriangles t = triangulate(p);
  REQUIRE(t.triangles.size() == 8);
  CHECK(t.degenerate == 0);
  CHECK(t.forced == 0);
  CHECK(total_area(p, t.triangles) == doctest::Approx(12.0).epsilon(1e-12));
  CHECK(hits_at(p, t.triangles, 2.0, 2.0) == 0);  // the hole
  CHECK(hits_at(p, t.triangles, 1.5, 2.5) == 0);
  for (const auto& [x, y] : std::vector<std::array<double, 2>>{{0.37, 0.61}, {3.41, 2.13}, {2.17, 3.53}, {0.53, 2.27}, {2.11, 0.29}})
    CHECK(hits_at(p, t.triangles, x, y) == 1);
  // Negative control: the fan from corner 0 covers the hole.
  CHECK(hits_at(p, fan(p.corners.size()), 2.0, 2.0) > 0);
}

TEST_CASE("triangulate: a slightly non-planar concave face projects onto its best-fit plane") {
  // The L, bent: z = 0.01 x y (and tilted about x by a quarter turn's tenth, so no axis is
  // the normal). Seen along the best-fit normal it is still the L.
  Polygon p;
  const double tilt = 0.157;
  for (const auto& [x, y] : kL) {
    const double z = 0.01 * x * y;
    p.positions.emplace_back(float(x), float(y * std::cos(tilt) - z * std::sin(tilt)),
                             float(y * std::sin(tilt) + z * std::cos(tilt)));
  }
  p.corners = {0, 1, 2, 3, 4, 5};
  const PolygonTriangles t = triangulate(p);
  REQUIRE(t.triangles.size() == 4);
  CHECK(t.forced == 0);
  CHECK(t.degenerate == 0);
  // Areas: within the bend's effect (below 1 %) of the flat L's 3.
  CHECK(total_area(p, t.triangles) == doctest::Approx(3.0).epsilon(0.01));
  // Rays along the tilted plane's normal through the notch and through the L.
  const Eigen::Vector3d normal(0, -std::sin(tilt), std::cos(tilt));
  auto hits = [&](double x, double y) {
    const Eigen::Vector3d on_plane(x, y * std::cos(tilt), y * std::sin(tilt));
    int n = 0;
    for (const Tri& tri : t.triangles) n += ray_hits(p, tri, on_plane + 10 * normal, -normal) ? 1 : 0;
    return n;
  };
  CHECK(hits(1.5, 1.5) == 0);
  CHECK(hits(0.43, 1.71) == 1);
  CHECK(hits(1.73, 0.41) == 1);
}

TEST_CASE("triangulate: collinear runs give n - 2 triangles, none of them flat") {
  // A 4 x 1 rectangle with three extra corners on its bottom edge and one on its top, and a
  // U whose inner walls carry collinear corners too.
  const std::vector<std::array<float, 2>> rect = {{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {4, 1}, {2, 1}, {0, 1}};
  const std::vector<std::array<float, 2>> u = {{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 2}, {2, 1},
                                               {1, 1}, {1, 2}, {1, 3}, {0, 3}, {0, 2}, {0, 1}};
  for (const auto& xy : {rect, u}) {
    const Polygon p = planar(xy);
    const PolygonTriangles t = triangulate(p);
    CHECK(t.triangles.size() == xy.size() - 2);
    CHECK(t.degenerate == 0);
    CHECK(t.forced == 0);
    CHECK(total_area(p, t.triangles) == doctest::Approx(shoelace(xy)).epsilon(1e-12));
    for (const Tri& tri : t.triangles) CHECK(area(p, tri) > 0.1);
  }
  const Polygon pu = planar(u);
  CHECK(hits_at(pu, triangulate(pu).triangles, 1.5, 2.0) == 0);  // inside the U's slot
  CHECK(hits_at(pu, triangulate(pu).triangles, 0.43, 2.61) == 1);
}

TEST_CASE("triangulate: repeated and collinear corners are kept as counted zero-area triangles") {
  // A quad whose second corner repeats (f 1 2 2 3): two triangles, one of them flat.
  Polygon p = planar({{0, 0}, {1, 0}, {0, 1}});
  p.corners = {0, 1, 1, 2};
  PolygonTriangles t = triangulate(p);
  CHECK(t.triangles.size() == 2);
  CHECK(t.degenerate == 1);
  CHECK(t.forced == 0);
  CHECK(total_area(p, t.triangles) == doctest::Approx(0.5));
  // Four corners on a line: nothing to cover, two flat triangles.
  t = triangulate(planar({{0, 0}, {1, 1}, {2, 2}, {3, 3}}));
  CHECK(t.triangles.size() == 2);
  CHECK(t.degenerate == 2);
}

TEST_CASE("triangulate: a convex polygon gives the fan (0, i, i + 1), as files triangulated before") {
  std::vector<std::array<float, 2>> hexagon;
  for (int i = 0; i < 6; ++i) hexagon.push_back({float(std::cos(i * M_PI / 3)), float(std::sin(i * M_PI / 3))});
  const PolygonTriangles t = triangulate(planar(hexagon));
  CHECK(t.triangles == fan(6));
  // The other winding too (the polygon's own winding is kept, so normals keep their side).
  std::reverse(hexagon.begin(), hexagon.end());
  CHECK(triangulate(planar(hexagon)).triangles == fan(6));
  // Fewer than three corners: nothing; three: the triangle itself.
  CHECK(triangulate(planar({{0, 0}, {1, 0}})).triangles.empty());
  CHECK(triangulate(planar({{0, 0}, {1, 0}, {0, 1}})).triangles == fan(3));
}

TEST_CASE("triangulate: random star-shaped polygons against point-in-polygon and the shoelace area") {
  std::mt19937 random(14);
  std::uniform_real_distribution<float> radius(0.2f, 1.0f), coordinate(-1.0f, 1.0f);
  for (int k = 0; k < 200; ++k) {
    const size_t n = 4 + size_t(k % 37);
    std::vector<std::array<float, 2>> xy;
    for (size_t i = 0; i < n; ++i) {
      const double angle = 2 * M_PI * (double(i) + 0.5 * coordinate(random)) / double(n);
      const float r = radius(random);
      xy.push_back({float(r * std::cos(angle)), float(r * std::sin(angle))});
    }
    const Polygon p = planar(xy);
    const PolygonTriangles t = triangulate(p);
    CAPTURE(k);
    REQUIRE(t.triangles.size() == n - 2);
    CHECK(t.forced == 0);
    CHECK(total_area(p, t.triangles) == doctest::Approx(std::abs(shoelace(xy))).epsilon(1e-9));
    for (int s = 0; s < 50; ++s) {
      const double x = coordinate(random), y = coordinate(random);
      CHECK(hits_at(p, t.triangles, x, y) == (inside(xy, x, y) ? 1 : 0));
    }
  }
}
