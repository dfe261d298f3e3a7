// Procedural geometry against closed-form areas and volumes. The signed volume
// (divergence theorem: sum of dot(v0, cross(v1, v2)) / 6) is positive and
// exact only when every triangle winds counter-clockwise seen from outside,
// so it checks orientation and geometry at once.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"

using namespace sensorcl;

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d corner(const Mesh& m, uint32_t tri, int c) {
  return m.positions[m.triangles[tri][c]].cast<double>();
}

// Unnormalised geometric normal, in double so thin triangles are not lost.
Eigen::Vector3d face_cross(const Mesh& m, uint32_t t) {
  const Eigen::Vector3d a = corner(m, t, 0);
  return (corner(m, t, 1) - a).cross(corner(m, t, 2) - a);
}

Eigen::Vector3d centroid(const Mesh& m, uint32_t t) {
  return (corner(m, t, 0) + corner(m, t, 1) + corner(m, t, 2)) / 3.0;
}

double total_area(const Mesh& m) {
  double a = 0.0;
  for (uint32_t t = 0; t < m.triangle_count(); ++t) a += 0.5 * face_cross(m, t).norm();
  return a;
}

double signed_volume(const Mesh& m) {
  double v = 0.0;
  for (uint32_t t = 0; t < m.triangle_count(); ++t)
    v += corner(m, t, 0).dot(corner(m, t, 1).cross(corner(m, t, 2))) / 6.0;
  return v;
}

double min_area(const Mesh& m) {
  double a = 1e300;
  for (uint32_t t = 0; t < m.triangle_count(); ++t) a = std::min(a, 0.5 * face_cross(m, t).norm());
  return a;
}

// For a convex closed mesh: every face normal points away from an interior point.
bool faces_point_away_from(const Mesh& m, const Eigen::Vector3d& inside) {
  for (uint32_t t = 0; t < m.triangle_count(); ++t)
    if (face_cross(m, t).dot(centroid(m, t) - inside) <= 0.0) return false;
  return true;
}

// Vertex normals filled, unit length, and on the same side as the faces using them.
bool normals_consistent(const Mesh& m) {
  if (m.normals.size() != m.positions.size()) return false;
  for (const auto& n : m.normals)
    if (std::abs(n.norm() - 1.0f) > 1e-5f) return false;
  for (uint32_t t = 0; t < m.triangle_count(); ++t)
    for (uint32_t v : m.triangles[t])
      if (m.normals[v].cast<double>().dot(face_cross(m, t)) <= 0.0) return false;
  return true;
}

// Area of the regular n-gon inscribed in a circle of radius r: the exact
// cross-section of make_cylinder / base of make_cone.
double polygon_area(double r, int n) { return 0.5 * n * r * r * std::sin(2.0 * kPi / n); }

}  // namespace

TEST_CASE("procedural: plane area, bounds and normals") {
  const Mesh m = make_plane(4.0f, 2.0f, 3, 5);
  m.validate("plane");
  CHECK(m.vertex_count() == 4 * 6);
  CHECK(m.triangle_count() == 2 * 3 * 5);
  CHECK(total_area(m) == doctest::Approx(8.0).epsilon(1e-6));
  for (uint32_t t = 0; t < m.triangle_count(); ++t) CHECK(face_cross(m, t).normalized().z() > 0.999999);
  for (const auto& n : m.normals) CHECK(n == Eigen::Vector3f::UnitZ());
  for (const auto& p : m.positions) {
    CHECK(p.z() == 0.0f);
    CHECK(std::abs(p.x()) <= 2.0f);
    CHECK(std::abs(p.y()) <= 1.0f);
  }
  CHECK(m.positions.front() == Eigen::Vector3f(-2.0f, -1.0f, 0.0f));
  CHECK(m.positions.back() == Eigen::Vector3f(2.0f, 1.0f, 0.0f));
  CHECK_THROWS_AS(make_plane(1.0f, 1.0f, 0, 1), Error);
  CHECK_THROWS_AS(make_plane(-1.0f, 1.0f), Error);
}

TEST_CASE("procedural: box area and signed volume prove outward winding") {
  const float x = 1.0f, y = 2.0f, z = 3.0f;
  const Mesh m = make_box({x, y, z});
  m.validate("box");
  CHECK(m.triangle_count() == 12);
  CHECK(m.vertex_count() == 24);
  CHECK(total_area(m) == doctest::Approx(8.0 * (x * y + y * z + z * x)).epsilon(1e-6));
  CHECK(signed_volume(m) == doctest::Approx(8.0 * x * y * z).epsilon(1e-6));
  CHECK(faces_point_away_from(m, Eigen::Vector3d::Zero()));
  CHECK(normals_consistent(m));
  for (const auto& p : m.positions) CHECK(p.cwiseAbs() == Eigen::Vector3f(x, y, z));
  CHECK_THROWS_AS(make_box({1.0f, 0.0f, 1.0f}), Error);
}

TEST_CASE("procedural: uv sphere converges to the analytic volume and area") {
  const double r = 2.0;
  const double volume = 4.0 / 3.0 * kPi * r * r * r, area = 4.0 * kPi * r * r;
  auto rel_error = [](double got, double want) { return std::abs(got - want) / want; };

  const Mesh fine = make_uv_sphere(static_cast<float>(r), 64, 32);
  fine.validate("sphere");
  CHECK(fine.triangle_count() == 2 * 64 * 31);
  CHECK(fine.vertex_count() == 2 + 64 * 31);
  // An inscribed polyhedron errs by O(step^2); step = pi / 32 here.
  const double tol = std::pow(kPi / 32.0, 2.0);
  CHECK(rel_error(signed_volume(fine), volume) < tol);
  CHECK(rel_error(total_area(fine), area) < tol);
  CHECK(signed_volume(fine) < volume);  // inscribed: always inside the sphere

  const Mesh coarse = make_uv_sphere(static_cast<float>(r), 16, 8);
  CHECK(rel_error(signed_volume(coarse), volume) > rel_error(signed_volume(fine), volume));
  CHECK(rel_error(total_area(coarse), area) > rel_error(total_area(fine), area));

  for (const Mesh* m : {&fine, &coarse}) {
    // Fans at the poles: no degenerate triangle, even the polar ones.
    CHECK(min_area(*m) > 1e-4 * r * r);
    CHECK(faces_point_away_from(*m, Eigen::Vector3d::Zero()));
    CHECK(normals_consistent(*m));
    for (size_t i = 0; i < m->vertex_count(); ++i) {
      CHECK(m->positions[i].norm() == doctest::Approx(r).epsilon(1e-6));
      CHECK((m->normals[i] - m->positions[i] / static_cast<float>(r)).norm() < 1e-6f);
    }
  }
  CHECK_THROWS_AS(make_uv_sphere(1.0f, 2, 4), Error);
  CHECK_THROWS_AS(make_uv_sphere(1.0f, 8, 1), Error);
}

TEST_CASE("procedural: cylinder and cone are closed with exact polygonal volume") {
  const float r = 1.5f, h = 3.0f;
  const int n = 24;
  const Mesh cyl = make_cylinder(r, h, n, true);
  cyl.validate("cylinder");
  CHECK(cyl.triangle_count() == 4 * n);
  CHECK(signed_volume(cyl) == doctest::Approx(polygon_area(r, n) * h).epsilon(1e-5));
  CHECK(total_area(cyl) == doctest::Approx(2.0 * polygon_area(r, n) + n * 2.0 * r * std::sin(kPi / n) * h)
                               .epsilon(1e-5));
  CHECK(faces_point_away_from(cyl, {0.0, 0.0, h / 2.0}));
  CHECK(normals_consistent(cyl));

  const Mesh tube = make_cylinder(r, h, n, false);
  CHECK(tube.triangle_count() == 2 * n);
  for (uint32_t t = 0; t < tube.triangle_count(); ++t) {
    const Eigen::Vector3d c = centroid(tube, t);
    CHECK(face_cross(tube, t).dot(Eigen::Vector3d(c.x(), c.y(), 0.0)) > 0.0);  // radially out
  }

  const Mesh cone = make_cone(r, h, n);
  cone.validate("cone");
  CHECK(cone.triangle_count() == 2 * n);
  CHECK(signed_volume(cone) == doctest::Approx(polygon_area(r, n) * h / 3.0).epsilon(1e-5));
  CHECK(faces_point_away_from(cone, {0.0, 0.0, h / 4.0}));
  CHECK(normals_consistent(cone));
  CHECK(min_area(cone) > 1e-3);
  for (const auto& p : cone.positions) CHECK((p.z() >= 0.0f && p.z() <= h));

  CHECK_THROWS_AS(make_cylinder(0.0f, 1.0f, 8, true), Error);
  CHECK_THROWS_AS(make_cone(1.0f, 1.0f, 2), Error);
}

TEST_CASE("procedural: heightfield keeps every input height") {
  const int nx = 5, ny = 4;
  const float sx = 8.0f, sy = 3.0f;
  std::vector<float> heights(nx * ny);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) heights[j * nx + i] = 0.25f * i - 0.5f * j + 0.125f * ((i * j) % 3);
  const Mesh m = make_heightfield(heights, nx, ny, sx, sy);
  m.validate("heightfield");
  CHECK(m.vertex_count() == static_cast<size_t>(nx * ny));
  CHECK(m.triangle_count() == static_cast<size_t>(2 * (nx - 1) * (ny - 1)));
  for (int k = 0; k < nx * ny; ++k) CHECK(m.positions[k].z() == heights[k]);
  CHECK(m.positions[0].head<2>() == Eigen::Vector2f(-sx / 2, -sy / 2));
  CHECK(m.positions[nx * ny - 1].head<2>() == Eigen::Vector2f(sx / 2, sy / 2));
  CHECK(m.positions[1].x() - m.positions[0].x() == doctest::Approx(sx / (nx - 1)));
  for (uint32_t t = 0; t < m.triangle_count(); ++t) CHECK(face_cross(m, t).z() > 0.0);
  CHECK(normals_consistent(m));

  // On a tilted plane, central differences give the exact normal everywhere.
  std::vector<float> tilted(nx * ny, 0.0f);
  const Mesh flat = make_heightfield(tilted, nx, ny, sx, sy);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      tilted[j * nx + i] = 0.3f * flat.positions[j * nx + i].x() - 0.2f * flat.positions[j * nx + i].y();
  const Mesh slope = make_heightfield(tilted, nx, ny, sx, sy);
  const Eigen::Vector3f expected = Eigen::Vector3f(-0.3f, 0.2f, 1.0f).normalized();
  for (const auto& n : slope.normals) CHECK((n - expected).norm() < 1e-5f);

  CHECK_THROWS_AS(make_heightfield(heights, 1, nx * ny, sx, sy), Error);
  CHECK_THROWS_AS(make_heightfield(heights, nx, ny + 1, sx, sy), Error);
  CHECK_THROWS_AS(make_heightfield(heights, nx, ny, 0.0f, sy), Error);
  std::vector<float> bad = heights;
  bad[3] = std::nanf("");
  CHECK_THROWS_AS(make_heightfield(bad, nx, ny, sx, sy), Error);
}

TEST_CASE("procedural: terrain heights are deterministic in the seed") {
  const auto a = terrain_heights(65, 65, 200.0f, 200.0f, 7);
  const auto b = terrain_heights(65, 65, 200.0f, 200.0f, 7);
  const auto c = terrain_heights(65, 65, 200.0f, 200.0f, 8);
  REQUIRE(a.size() == 65u * 65u);
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
  size_t differ = 0;
  for (size_t k = 0; k < a.size(); ++k) differ += a[k] != c[k];
  CHECK(differ > a.size() * 9 / 10);

  // Rolling hills of a few metres, not a flat or wild surface.
  const auto [lo, hi] = std::minmax_element(a.begin(), a.end());
  CHECK(*hi - *lo > 2.0f);
  CHECK(*lo > -6.0f);
  CHECK(*hi < 6.0f);
  const float step = 200.0f / 64.0f;
  float steepest = 0.0f;
  for (int j = 0; j < 65; ++j)
    for (int i = 0; i + 1 < 65; ++i) steepest = std::max(steepest, std::abs(a[j * 65 + i + 1] - a[j * 65 + i]) / step);
  CHECK(steepest < 1.0f);

  // Samples of one continuous function: independent of the grid resolution.
  const auto coarse = terrain_heights(3, 3, 200.0f, 200.0f, 7);
  CHECK(coarse[4] == terrain_height(0.0f, 0.0f, 7));
  CHECK(coarse[4] == a[32 * 65 + 32]);
  CHECK_THROWS_AS(terrain_heights(1, 5, 10.0f, 10.0f, 1), Error);
}

namespace {

// Transform and ids of every instance, for bitwise comparison of two builds.
bool same_instances(const Scene& a, const Scene& b) {
  if (a.instance_count() != b.instance_count()) return false;
  for (InstanceId i = 0; i < a.instance_count(); ++i) {
    const Instance &x = a.instance(i), &y = b.instance(i);
    if (x.mesh != y.mesh || x.user_id != y.user_id || x.class_id != y.class_id) return false;
    if (std::memcmp(x.object_to_world.data(), y.object_to_world.data(), 16 * sizeof(float)) != 0) return false;
  }
  return true;
}

// Built once for all reference-scene cases: the terrain BVH is the slow part.
struct Reference {
  Scene scene;
  ReferenceSceneInfo info;
};
const Reference& reference() {
  static const Reference built = [] {
    Reference r;
    r.info = build_reference_scene(r.scene);
    return r;
  }();
  return built;
}

}  // namespace

TEST_CASE("procedural: reference scene terrain and counts") {
  const auto& [scene, info] = reference();
  const Mesh& terrain = scene.mesh(info.terrain_mesh);
  CHECK(info.terrain_triangles >= 165000);
  CHECK(info.terrain_triangles <= 180000);
  CHECK(terrain.triangle_count() == info.terrain_triangles);
  CHECK(terrain.materials.at(0).lidar_reflectance == doctest::Approx(0.25f));
  const Instance& ground = scene.instance(info.terrain_instance);
  CHECK(ground.user_id == 1);
  CHECK(ground.class_id == 1);
  CHECK(info.tree_instances.size() >= 150);
  CHECK(info.tree_instances.size() <= 250);
  CHECK(info.instance_count == 1 + info.tree_instances.size());
  CHECK(scene.instance_count() == info.instance_count);
  CHECK(info.tree_meshes.size() >= 3);
  size_t tree_triangles = 0;
  for (InstanceId id : info.tree_instances) tree_triangles += scene.mesh(scene.instance(id).mesh).triangle_count();
  CHECK(info.tree_triangles == tree_triangles);
}

TEST_CASE("procedural: reference scene trees are inside the square and rooted") {
  const auto& [scene, info] = reference();
  for (MeshId id : info.tree_meshes) {
    const Mesh& tree = scene.mesh(id);
    REQUIRE(tree.materials.size() == 2);
    CHECK(tree.face_materials.size() == tree.triangle_count());
    CHECK(tree.materials[1].albedo.y() > tree.materials[1].albedo.x());  // green canopy
    CHECK(tree.materials[1].lidar_reflectance == doctest::Approx(0.45f));
  }
  const float half = 0.5f * kReferenceSceneSize;
  for (size_t i = 0; i < info.tree_instances.size(); ++i) {
    const Instance& tree = scene.instance(info.tree_instances[i]);
    CHECK(tree.user_id == 100 + i);
    CHECK(tree.class_id == 2);
    float extent = 0.0f;  // every world vertex within the square
    for (const auto& p : scene.mesh(tree.mesh).positions)
      extent = std::max(extent, (tree.object_to_world * p).head<2>().cwiseAbs().maxCoeff());
    CHECK(extent < half);
    const Eigen::Vector3f base = tree.object_to_world.translation();
    CHECK(base.z() < info.ground_height(base.x(), base.y()) - 0.1f);  // sunk, never floating
  }
}

TEST_CASE("procedural: reference scene ground_height lies on the terrain triangles") {
  const auto& [scene, info] = reference();
  const Mesh& terrain = scene.mesh(info.terrain_mesh);
  float worst_vertex = 0.0f;
  for (const auto& p : terrain.positions)
    worst_vertex = std::max(worst_vertex, std::abs(info.ground_height(p.x(), p.y()) - p.z()));
  CHECK(worst_vertex < 1e-4f);
  float worst_centroid = 0.0f;  // inside triangles too, not only at the grid points
  for (uint32_t t = 0; t < terrain.triangle_count(); t += 97) {
    const Eigen::Vector3d c = centroid(terrain, t);
    const float h = info.ground_height(static_cast<float>(c.x()), static_cast<float>(c.y()));
    worst_centroid = std::max(worst_centroid, std::abs(h - static_cast<float>(c.z())));
  }
  CHECK(worst_centroid < 1e-4f);
}

TEST_CASE("procedural: reference scene is deterministic in the seed") {
  const auto& [scene, info] = reference();
  Scene again, other;
  const ReferenceSceneInfo info_again = build_reference_scene(again);
  build_reference_scene(other, 2);
  CHECK(same_instances(scene, again));
  CHECK_FALSE(same_instances(scene, other));
  CHECK(info_again.heights == info.heights);
  const Mesh &t1 = scene.mesh(info.terrain_mesh), &t2 = again.mesh(info_again.terrain_mesh);
  REQUIRE(t1.positions.size() == t2.positions.size());
  CHECK(std::memcmp(t1.positions.data(), t2.positions.data(), t1.positions.size() * sizeof(Eigen::Vector3f)) == 0);
}

TEST_CASE("procedural: ColorChecker scene has the 24 published patches, linearised") {
  CHECK(srgb_to_linear(0.0f) == 0.0f);
  CHECK(srgb_to_linear(1.0f) == doctest::Approx(1.0f).epsilon(1e-6));
  CHECK(srgb_to_linear(0.04045f) == doctest::Approx(0.04045f / 12.92f));
  CHECK(srgb_to_linear(0.5f) == doctest::Approx(0.214041f).epsilon(1e-5));  // ((0.5+0.055)/1.055)^2.4
  // Continuous at the threshold (both branches agree to 1e-6).
  CHECK(std::abs(srgb_to_linear(0.04046f) - srgb_to_linear(0.04045f)) < 1e-5f);

  const auto& patches = colorchecker_patches();
  CHECK(std::string(patches[0].name) == "dark skin");
  CHECK(patches[0].srgb == std::array<uint8_t, 3>{115, 82, 68});
  CHECK(std::string(patches[18].name) == "white 9.5");
  CHECK(std::string(patches[23].name) == "black 2");
  for (int i = 18; i < 23; ++i) CHECK(patches[i].srgb[1] > patches[i + 1].srgb[1]);  // grey scale descends

  Scene scene;
  const ColorCheckerSceneInfo info = build_colorchecker_scene(scene, 2.0f, 0.2f);
  CHECK(scene.instance_count() == 1);
  const Mesh& m = scene.mesh(info.mesh);
  CHECK(m.triangle_count() == 24 * 2 + 2 + 2);
  REQUIRE(m.materials.size() == 26);
  for (int i = 0; i < 24; ++i) {
    CHECK(m.materials[i].name == patches[i].name);
    for (int c = 0; c < 3; ++c) {
      CHECK(info.albedo[i][c] == doctest::Approx(srgb_to_linear(patches[i].srgb[c] / 255.0f)));
      CHECK(m.materials[i].albedo[c] == info.albedo[i][c]);
    }
    CHECK(m.material_of(2 * i) == uint32_t(i));
    CHECK(m.material_of(2 * i + 1) == uint32_t(i));
    // The patch's triangles are centred on its centre and face the origin (-x).
    const Eigen::Vector3d c = (centroid(m, 2 * i) + centroid(m, 2 * i + 1)) / 2;
    CHECK((c - info.patch_centres[i].cast<double>()).norm() < 0.03);
    CHECK(face_cross(m, 2 * i).normalized().x() == doctest::Approx(-1.0));
  }
  // Linear albedo of white 9.5 (sRGB 243) and black 2 (sRGB 52).
  CHECK(info.albedo[18][0] == doctest::Approx(0.8963).epsilon(1e-3));
  CHECK(info.albedo[23][0] == doctest::Approx(0.0343).epsilon(1e-2));
  // Chart order: dark skin top left as seen from the origin (y left, z up), black 2 bottom right.
  CHECK(info.patch_centres[0].y() > info.patch_centres[5].y());
  CHECK(info.patch_centres[0].z() > info.patch_centres[18].z());
  CHECK(info.patch_centres[23].y() < 0);
  CHECK(info.patch_centres[23].z() < 0);
  CHECK(info.patch_centres[0].x() == doctest::Approx(2.0f - kColorCheckerRelief));
  CHECK(info.chart_width == doctest::Approx(6 * 0.2 + 7 * 0.05));
  CHECK(info.chart_height == doctest::Approx(4 * 0.2 + 5 * 0.05));
  CHECK(face_cross(m, 50).normalized().z() == doctest::Approx(1.0));  // ground faces up
  CHECK(info.ground_z < info.patch_centres[23].z());
  CHECK_THROWS_AS(build_colorchecker_scene(scene, 0.0f), Error);
  CHECK_THROWS_AS(build_colorchecker_scene(scene, 1.0f, -1.0f), Error);
}
