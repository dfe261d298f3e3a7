// The ray caster against analytic answers and a brute-force double-precision
// reference, for packet widths 16 (CPU path) and 1 (GPU path).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "tests/reference_raycast.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
using Eigen::Vector3f;

namespace {

Ray make_ray(const Vector3f& o, const Vector3f& d, float tmin = 0.0f, float tmax = INFINITY) {
  return Ray{{o.x(), o.y(), o.z()}, tmin, {d.x(), d.y(), d.z()}, tmax};
}

// Three draws in a fixed order: the arguments of Vector3f(d(rng), d(rng),
// d(rng)) are evaluated in an unspecified order (GCC and clang differ).
template <class Distribution>
Vector3f draw3(std::mt19937& rng, Distribution& d) {
  const float x = d(rng), y = d(rng), z = d(rng);
  return {x, y, z};
}

Mesh random_soup(std::mt19937& rng, int n, float extent, float size) {
  std::uniform_real_distribution<float> pos(-extent, extent), off(-size, size);
  Mesh m;
  for (int i = 0; i < n; ++i) {
    const Vector3f c = draw3(rng, pos);
    const auto base = static_cast<uint32_t>(m.positions.size());
    for (int k = 0; k < 3; ++k) m.positions.push_back(c + draw3(rng, off));
    m.triangles.push_back({base, base + 1, base + 2});
  }
  return m;
}

std::vector<Ray> random_rays(std::mt19937& rng, int n, float extent) {
  std::uniform_real_distribution<float> pos(-extent, extent);
  std::normal_distribution<float> dir(0.0f, 1.0f);
  std::vector<Ray> rays;
  for (int i = 0; i < n; ++i) {
    const Vector3f o = draw3(rng, pos);
    rays.push_back(make_ray(o, draw3(rng, dir)));
  }
  return rays;
}

// Closed mesh: octahedron subdivided `levels` times, projected to the unit sphere.
Mesh closed_sphere(int levels) {
  Mesh m;
  m.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  m.triangles = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.positions.push_back((m.positions[a] + m.positions[b]).normalized());
      return mid[key] = static_cast<uint32_t>(m.positions.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (auto t : m.triangles) {
      const uint32_t ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({ab, t[1], bc});
      next.push_back({ca, bc, t[2]});
      next.push_back({ab, bc, ca});
    }
    m.triangles = next;
  }
  return m;
}

// Compares against the reference; a different triangle is accepted only when
// the reference puts it at the same distance (a tie on a shared edge).
void check_against_reference(const Scene& scene, const std::vector<Ray>& rays, const std::vector<Hit>& hits) {
  int hits_seen = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const test::RefHit ref = test::reference_cast(scene, rays[i]);
    CAPTURE(i);
    if (ref.instance == SCL_NO_HIT) {
      CHECK(hits[i].triangle == SCL_NO_HIT);
      continue;
    }
    ++hits_seen;
    REQUIRE(hits[i].triangle != SCL_NO_HIT);
    // Same triangle or a tie with it (a shared edge): within the float error.
    CHECK(std::abs(hits[i].t - ref.t) <= test::distance_tolerance(scene, rays[i], ref));
  }
  CHECK(hits_seen > 0);
}

DeviceScene synced(const Scene& scene) {
  DeviceScene ds(test::device());
  ds.sync(scene);
  return ds;
}

}  // namespace

TEST_CASE("raycast: a ray facing a plane at distance d returns d, normal and barycentrics") {
  Mesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  Scene scene;
  const InstanceId inst =
      scene.add_instance(scene.add_mesh(quad, "quad"), Eigen::Affine3f(Eigen::Translation3f(0, 0, -7.25f)));
  const DeviceScene ds = synced(scene);
  for (int width : {16, 1}) {
    RayCaster caster(test::device(), width);
    const auto hits = caster.cast(ds, {make_ray({0.5f, -0.25f, 0}, {0, 0, -1}), make_ray({0, 0, 0}, {0, 0, 1})});
    CHECK(hits[0].t == doctest::Approx(7.25).epsilon(1e-6));
    CHECK(hits[0].instance == inst);
    CHECK(hits[0].triangle == 0);  // x > y: below the diagonal
    CHECK(hits[0].normal[2] == doctest::Approx(1.0));  // faces the ray origin
    // p = v0 + u (v1 - v0) + v (v2 - v0) reproduces the hit point.
    const Vector3f p = quad.positions[0] + hits[0].u * (quad.positions[1] - quad.positions[0]) +
                       hits[0].v * (quad.positions[2] - quad.positions[0]);
    CHECK(p.x() == doctest::Approx(0.5f));
    CHECK(p.y() == doctest::Approx(-0.25f));
    CHECK(hits[1].triangle == SCL_NO_HIT);
    CHECK(std::isinf(hits[1].t));
  }
}

TEST_CASE("raycast: random triangle soups match the brute-force reference") {
  std::mt19937 rng(7);
  Scene scene;
  scene.add_instance(scene.add_mesh(random_soup(rng, 600, 10.0f, 1.5f), "soup"));
  const auto rays = random_rays(rng, 1500, 12.0f);
  const DeviceScene ds = synced(scene);
  for (int width : {16, 8, 1}) {
    CAPTURE(width);
    RayCaster caster(test::device(), width);
    check_against_reference(scene, rays, caster.cast(ds, rays));
  }
  RayCaster sorted(test::device());
  check_against_reference(scene, rays, sorted.cast(ds, rays, {.sort_for_coherence = true}));
}

TEST_CASE("raycast: instanced, rotated and scaled meshes match the reference") {
  std::mt19937 rng(11);
  Scene scene;
  const MeshId soup = scene.add_mesh(random_soup(rng, 200, 3.0f, 0.8f), "soup");
  const MeshId ball = scene.add_mesh(closed_sphere(2), "ball");
  for (int i = 0; i < 6; ++i) {
    Eigen::Affine3f xf = Eigen::Translation3f(6.0f * (i - 2.5f), 2.0f * (i % 2), 0.5f * i) *
                         Eigen::AngleAxisf(0.4f * i, Vector3f(1, 2, 3).normalized()) *
                         Eigen::Scaling(0.5f + 0.3f * i, 1.0f, 0.8f);
    scene.add_instance(i % 2 ? soup : ball, xf, 100 + i);
  }
  const auto rays = random_rays(rng, 1500, 15.0f);
  const DeviceScene ds = synced(scene);
  for (int width : {16, 1}) {
    RayCaster caster(test::device(), width);
    check_against_reference(scene, rays, caster.cast(ds, rays));
  }
}

TEST_CASE("raycast: rays through shared edges and vertices of a closed mesh never pass through") {
  const Mesh ball = closed_sphere(3);
  Scene scene;
  scene.add_instance(scene.add_mesh(ball, "ball"), Eigen::Affine3f(Eigen::Translation3f(0.1f, -0.2f, 0.3f)));
  std::vector<Ray> rays;
  const Vector3f center(0.1f, -0.2f, 0.3f);
  // From an off-centre inside point and from outside, aimed at vertices and at
  // points on edges (which are shared by exactly two triangles).
  const Vector3f inside = center + Vector3f(0.123f, -0.071f, 0.05f);
  for (const auto& t : ball.triangles)
    for (int e = 0; e < 3; ++e) {
      const Vector3f a = ball.positions[t[e]] + center, b = ball.positions[t[(e + 1) % 3]] + center;
      for (float s : {0.0f, 0.25f, 0.5f, 0.8f}) {
        const Vector3f target = a + s * (b - a);
        rays.push_back(make_ray(inside, target - inside));
        const Vector3f outside = center + 3.0f * (target - center).normalized() + Vector3f(0.01f, 0.02f, 0);
        rays.push_back(make_ray(outside, target - outside));
      }
    }
  const DeviceScene ds = synced(scene);
  for (int width : {16, 1}) {
    RayCaster caster(test::device(), width);
    const auto hits = caster.cast(ds, rays);
    int misses = 0;
    for (const Hit& h : hits) misses += h.triangle == SCL_NO_HIT;
    CHECK(misses == 0);
  }
}

TEST_CASE("raycast: an empty scene and empty ray lists give misses, not errors") {
  Scene scene;
  const DeviceScene ds = synced(scene);
  RayCaster caster(test::device());
  const auto hits = caster.cast(ds, {make_ray({0, 0, 0}, {1, 0, 0}), make_ray({1, 2, 3}, {0, 0, -1})});
  for (const Hit& h : hits) CHECK(h.triangle == SCL_NO_HIT);
  CHECK(caster.cast(ds, {}).empty());
  CHECK(caster.occluded(ds, {make_ray({0, 0, 0}, {1, 0, 0})}) == std::vector<int>{0});
}

TEST_CASE("raycast: degenerate and zero-area triangles are never hit") {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {5, 5, 5}};
  m.triangles = {{0, 1, 2},   // collinear
                 {3, 3, 3},   // one point
                 {0, 0, 3},   // repeated vertex
                 {0, 1, 3}};  // the only real one
  Scene scene;
  scene.add_instance(scene.add_mesh(m, "degenerate"));
  const DeviceScene ds = synced(scene);
  RayCaster caster(test::device());
  const auto hits = caster.cast(ds, {make_ray({0.5f, 0, 1}, {0, 0, -1}), make_ray({0, 0.5f, 1}, {0, 0, -1}),
                                     make_ray({0.2f, 0.2f, 1}, {0, 0, -1}), make_ray({1.5f, 0, -1}, {0, 0, 1}),
                                     make_ray({-1, 0, 0}, {1, 0, 0})});
  CHECK(hits[0].triangle == 3);  // on the edge shared with the collinear triangle
  CHECK(hits[1].triangle == 3);
  CHECK(hits[2].triangle == 3);
  CHECK(hits[3].triangle == SCL_NO_HIT);  // only the collinear sliver is there
  for (const Hit& h : hits) CHECK(h.triangle != 0);
}

TEST_CASE("raycast: rays starting inside a closed mesh hit its inside") {
  Scene scene;
  scene.add_instance(scene.add_mesh(closed_sphere(4), "ball"), Eigen::Affine3f(Eigen::Scaling(10.0f)));
  std::mt19937 rng(3);
  auto rays = random_rays(rng, 300, 2.0f);
  const DeviceScene ds = synced(scene);
  RayCaster caster(test::device());
  const auto hits = caster.cast(ds, rays);
  for (size_t i = 0; i < rays.size(); ++i) {
    REQUIRE(hits[i].triangle != SCL_NO_HIT);
    const Vector3f o(rays[i].org), d(rays[i].dir);
    const float r = (o + hits[i].t * d).norm();
    CHECK(r == doctest::Approx(10.0).epsilon(0.005));  // the tessellation stays within 0.5% of r
    CHECK((o + hits[i].t * d).dot(Vector3f(hits[i].normal)) < 0);  // the normal faces the inside origin
  }
}

TEST_CASE("raycast: occlusion agrees with closest hit inside (tmin, tmax)") {
  std::mt19937 rng(5);
  Scene scene;
  scene.add_instance(scene.add_mesh(random_soup(rng, 400, 8.0f, 1.0f), "soup"));
  auto rays = random_rays(rng, 2000, 10.0f);
  std::uniform_real_distribution<float> len(0.5f, 12.0f);
  for (auto& r : rays) {
    r.tmin = 0.01f;
    r.tmax = len(rng);
  }
  const DeviceScene ds = synced(scene);
  for (int width : {16, 1}) {
    RayCaster caster(test::device(), width);
    const auto hits = caster.cast(ds, rays);
    const auto occ = caster.occluded(ds, rays);
    int blocked = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      CHECK(occ[i] == (hits[i].triangle != SCL_NO_HIT ? 1 : 0));
      blocked += occ[i];
    }
    CHECK(blocked > 50);
    CHECK(blocked < 1950);
  }
}

TEST_CASE("raycast: moving an instance re-uploads only the top level") {
  Mesh quad;
  quad.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  quad.triangles = {{0, 1, 2}, {0, 2, 3}};
  Scene scene;
  const InstanceId id = scene.add_instance(scene.add_mesh(quad, "quad"));
  DeviceScene ds(test::device());
  ds.sync(scene);
  const uint64_t first_upload = ds.uploaded_bytes();
  RayCaster caster(test::device());
  const Ray down = make_ray({0.2f, 0.3f, 5}, {0, 0, -1});
  CHECK(caster.cast(ds, {down})[0].t == doctest::Approx(5.0f));
  scene.set_transform(id, Eigen::Affine3f(Eigen::Translation3f(0, 0, 2)));
  ds.sync(scene);
  CHECK(ds.uploaded_bytes() - first_upload == sizeof(BvhNode) + sizeof(DeviceInstance) + sizeof(DeviceInstanceShading));
  CHECK(caster.cast(ds, {down})[0].t == doctest::Approx(3.0f));
  scene.set_transform(id, Eigen::Affine3f(Eigen::Translation3f(5, 0, 2)));
  ds.sync(scene);
  CHECK(caster.cast(ds, {down})[0].triangle == SCL_NO_HIT);
}

TEST_CASE("raycast: bad instances and packet widths are rejected with sensorcl::Error") {
  Scene scene;
  CHECK_THROWS_AS(scene.add_instance(3), Error);
  Mesh empty;
  CHECK_THROWS_AS(scene.add_mesh(empty, "empty"), Error);
  CHECK_THROWS_AS(RayCaster(test::device(), 3), Error);
  // Vertex normals are shaded with (kernels/surface.h): a NaN one is bad input.
  Mesh nan_normal = make_box({1, 1, 1});
  nan_normal.normals[5].y() = std::nanf("");
  try {
    scene.add_mesh(nan_normal, "box.obj");
    FAIL("a NaN vertex normal was accepted");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("box.obj") != std::string::npos);
    CHECK(std::string(e.what()).find("normal of vertex 5") != std::string::npos);
  }
}

TEST_SUITE("multi-device") {
  TEST_CASE("raycast: every device of a set gives bit-identical hits") {
    auto& set = test::devices();
    MESSAGE("devices: " << set.size());
    CHECK(set.size() >= 2);  // run with POCL_DEVICES="pthread pthread pthread"
    std::mt19937 rng(9);
    Scene scene;
    scene.add_instance(scene.add_mesh(random_soup(rng, 500, 10.0f, 1.0f), "soup"));
    const auto rays = random_rays(rng, 2000, 12.0f);
    std::vector<std::vector<Hit>> all;
    for (auto& dev : set) {
      DeviceScene ds(*dev);
      ds.sync(scene);
      RayCaster caster(*dev);
      all.push_back(caster.cast(ds, rays));
    }
    for (size_t d = 1; d < all.size(); ++d)
      CHECK(std::memcmp(all[0].data(), all[d].data(), all[0].size() * sizeof(Hit)) == 0);
  }
}
