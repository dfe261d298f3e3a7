// The shaded camera (sensors/camera.hpp): projection through the lens,
// shading and shadows, supersampled coverage, depth, sky, FOV lens edges,
// bad input.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "engine/error.hpp"
#include "engine/sensor_manager.hpp"
#include "scene/procedural.hpp"
#include "sensors/camera.hpp"
#include "tests/camera_support.hpp"

using namespace sensorcl;

using test::at;
using test::channel;
using test::coloured;
using test::looking_down;
using test::render;

TEST_CASE("camera: pinhole - a small box shows up at its projected pixel") {
  Scene scene;
  const Eigen::Vector3f centre(5.0f, 0.9f, -0.6f);
  scene.add_instance(scene.add_mesh(make_box({0.1f, 0.1f, 0.1f}), "box"), at(centre.x(), centre.y(), centre.z()));
  CameraParams p;
  p.width = 64;
  p.height = 48;
  p.lens.hfov = 1.0;
  p.ambient = {1, 1, 1};
  const Frame f = render(scene, p);
  const Channel& inst = channel(f, "instance");
  CHECK(inst.width == 64);
  CHECK(inst.height == 48);
  Camera cam("probe", Mount{}, SensorTiming{}, p);
  const Eigen::Vector2d uv = cam.project(centre.cast<double>());
  // The box pixels' centroid (pixel centres) lands on the projection.
  double su = 0, sv = 0;
  int n = 0;
  for (uint32_t v = 0; v < inst.height; ++v)
    for (uint32_t u = 0; u < inst.width; ++u)
      if (inst.at(u, v) == 0.0f) {
        su += u + 0.5, sv += v + 0.5, ++n;
        CHECK(std::abs(u + 0.5 - uv.x()) < 2.5);
        CHECK(std::abs(v + 0.5 - uv.y()) < 2.5);
      } else {
        CHECK(inst.at(u, v) == -1.0f);
      }
  REQUIRE(n > 0);
  CHECK(std::abs(su / n - uv.x()) < 1.0);
  CHECK(std::abs(sv / n - uv.y()) < 1.0);
  CHECK(inst.at(uint32_t(uv.x()), uint32_t(uv.y())) == 0.0f);
  // Intrinsics: fx = (w/2) / tan(hfov/2).
  CHECK(cam.intrinsics().fx() == doctest::Approx(32.0 / std::tan(0.5)));
}

TEST_CASE("camera: a lit plane reads albedo cos(theta) E; its shadow is darker by exactly the direct term") {
  const Eigen::Vector3f albedo(0.6f, 0.4f, 0.2f);
  const double theta = 0.6;
  const Eigen::Vector3d E(2.0, 3.0, 4.0), ambient(0.1, 0.2, 0.05);
  Scene scene;
  scene.add_instance(scene.add_mesh(coloured(make_plane(100, 100), albedo), "ground"));
  // A floating box: its shadow falls at x = 1 * tan(theta), y = 0.
  scene.add_instance(scene.add_mesh(make_box({0.3f, 0.3f, 0.05f}), "box"), at(0, 0, 1));
  CameraParams p;
  p.width = 48;
  p.height = 48;
  p.lens.hfov = 1.2;
  p.ambient = ambient;
  p.lights.push_back(Light::directional({std::sin(theta), 0, -std::cos(theta)}, E));
  const Pose pose = looking_down(2.0);
  const Frame f = render(scene, p, pose);
  const Channel& color = channel(f, "color");
  const Channel& inst = channel(f, "instance");
  int lit = 0, dark = 0;
  for (uint32_t v = 0; v < color.height; ++v)
    for (uint32_t u = 0; u < color.width; ++u) {
      if (inst.at(u, v) != 0.0f) continue;  // the ground only
      const bool shadow = color.at(u, v, 0) < albedo[0] * (0.5 * std::cos(theta) * E[0] + ambient[0]);
      for (int c = 0; c < 3; ++c) {
        const double direct = albedo[c] * std::cos(theta) * E[c], amb = albedo[c] * ambient[c];
        CHECK(color.at(u, v, c) == doctest::Approx(shadow ? amb : direct + amb).epsilon(1e-4));
      }
      (shadow ? dark : lit)++;
    }
  CHECK(lit > 500);
  CHECK(dark > 20);
  // The predicted shadow centre is shadowed.
  Camera cam("probe", Mount{}, SensorTiming{}, p);
  const Eigen::Vector3d shadow_world(std::tan(theta), 0, 0);
  const Eigen::Vector3d in_sensor = pose.orientation.conjugate() * (shadow_world - pose.position);
  const Eigen::Vector2d uv = cam.project(in_sensor);
  REQUIRE(uv.x() > 0);
  REQUIRE(uv.y() > 0);
  CHECK(color.at(uint32_t(uv.x()), uint32_t(uv.y()), 1) == doctest::Approx(albedo[1] * ambient[1]).epsilon(1e-4));
  // Normals of the ground face the camera (+z).
  const Channel& normal = channel(f, "normal");
  CHECK(normal.components == 3);
  CHECK(normal.at(2, 2, 2) == doctest::Approx(1.0));
}

TEST_CASE("camera: a point light falls off with the inverse square of the distance") {
  const Eigen::Vector3f albedo(0.5f, 0.5f, 0.5f);
  Scene scene;
  scene.add_instance(scene.add_mesh(coloured(make_plane(100, 100), albedo), "ground"));
  CameraParams p;
  p.width = 9;
  p.height = 9;
  p.lens.hfov = 0.2;
  p.lights.push_back(Light::point({0, 0, 3}, {9, 9, 9}));
  const Frame f = render(scene, p, looking_down(2.0));
  // Centre pixel sees (0, 0, 0) straight below the light: E = I / 9.
  CHECK(channel(f, "color").at(4, 4, 0) == doctest::Approx(0.5 * 9.0 / 9.0).epsilon(1e-4));
}

TEST_CASE("camera: supersampling gives the fractional coverage of a corner at a known sub-pixel position") {
  // A wall whose corner in the image is at (4.6, 4.8) px: it covers px < 4.6
  // and py < 4.8. Pixel (4, 4) has 4 x 4 samples at 4 + (i + 0.5) / 4: 2
  // columns and 3 rows of them are covered, 6/16.
  CameraParams p;
  p.width = 8;
  p.height = 8;
  p.lens.hfov = 0.5;
  p.supersample = 4;
  p.ambient = {1, 1, 1};
  p.sky = {0, 0, 0};
  const double f = 4.0 / std::tan(0.25), d = 10.0;
  const double ye = (4.0 - 4.6) * d / f, ze = (4.0 - 4.8) * d / f;  // sensor y (left), z (up) of the edges
  const Eigen::Vector3f albedo(0.8f, 0.5f, 0.3f);
  Scene scene;
  const float hy = float((5.0 - ye) / 2), hz = float((5.0 - ze) / 2);
  scene.add_instance(scene.add_mesh(coloured(make_box({0.5f, hy, hz}), albedo), "wall"),
                     at(float(d) + 0.5f, float(ye) + hy, float(ze) + hz));
  const Frame fr = render(scene, p);
  const Channel& color = channel(fr, "color");
  REQUIRE(color.width == 8);
  REQUIRE(color.height == 8);
  CHECK(channel(fr, "depth").width == 8);
  CHECK(channel(fr, "instance").width == 8);
  for (int c = 0; c < 3; ++c) {
    CHECK(color.at(4, 4, c) == doctest::Approx(albedo[c] * 6.0 / 16.0).epsilon(1e-5));
    CHECK(color.at(3, 3, c) == doctest::Approx(albedo[c]).epsilon(1e-5));
    CHECK(color.at(4, 3, c) == doctest::Approx(albedo[c] * 2.0 / 4.0).epsilon(1e-5));  // column edge only
    CHECK(color.at(3, 4, c) == doctest::Approx(albedo[c] * 3.0 / 4.0).epsilon(1e-5));  // row edge only
    CHECK(color.at(5, 5, c) == 0.0f);
  }
}

TEST_CASE("camera: depth of a plane matches the analytic depth; misses read the sky") {
  const double d = 12.0;
  Scene scene;
  scene.add_instance(scene.add_mesh(make_box({0.5f, 50.0f, 50.0f}), "wall"), at(float(d) + 0.5f, 0, 0));
  CameraParams p;
  p.width = 32;
  p.height = 24;
  p.lens.hfov = 1.0;
  const Frame f = render(scene, p);
  const Channel& depth = channel(f, "depth");
  const Channel& normal = channel(f, "normal");
  const double fx = 16.0 / std::tan(0.5);
  for (uint32_t v = 0; v < depth.height; ++v)
    for (uint32_t u = 0; u < depth.width; ++u) {
      const double a = (u + 0.5 - 16.0) / fx, b = (v + 0.5 - 12.0) / fx;
      CHECK(depth.at(u, v) == doctest::Approx(d * std::sqrt(1 + a * a + b * b)).epsilon(1e-5));
      CHECK(normal.at(u, v, 0) == doctest::Approx(-1.0));
    }

  // Turned around: nothing but sky.
  Pose back;
  back.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  p.sky = {0.25, 0.5, 0.75};
  const Frame g = render(scene, p, back);
  const Channel& color = channel(g, "color");
  const Channel& gd = channel(g, "depth");
  const Channel& gi = channel(g, "instance");
  for (uint32_t v = 0; v < color.height; ++v)
    for (uint32_t u = 0; u < color.width; ++u) {
      CHECK(color.at(u, v, 0) == 0.25f);
      CHECK(color.at(u, v, 1) == 0.5f);
      CHECK(color.at(u, v, 2) == 0.75f);
      CHECK(std::isinf(gd.at(u, v)));
      CHECK(gi.at(u, v) == -1.0f);
    }
}

TEST_CASE("camera: the FOV lens's outermost columns see +-hFOV/2 (eq. 3.2, double precision)") {
  const double d = 5.0, hfov = 1.408, w = std::tan(hfov / 2);
  Scene scene;
  scene.add_instance(scene.add_mesh(make_box({0.5f, 100.0f, 100.0f}), "wall"), at(float(d) + 0.5f, 0, 0));
  CameraParams p;
  p.width = 64;
  p.height = 33;  // odd: row 16 is on the principal point's row
  p.lens = {.model = LensModel::FovLens, .hfov = hfov};
  // Pixel centres of columns 0 and 63 are half a column inside the edges
  // px = 0 and px = 64, which eq. 3.2 maps to exactly -+hFOV/2.
  const Frame f = render(scene, p);
  const Channel& depth = channel(f, "depth");
  const double fx = 32.0 / w, s = std::tan(w) / w;
  const auto theta = [&](double px) {  // eq. 3.2: tan(theta) = tan(rho) / s
    const double rho = std::abs(px - 32.0) / fx;
    return std::atan(std::tan(rho) / s);
  };
  CHECK(theta(0.0) == doctest::Approx(hfov / 2).epsilon(1e-12));
  CHECK(theta(64.0) == doctest::Approx(hfov / 2).epsilon(1e-12));
  for (uint32_t u : {0u, 1u, 31u, 62u, 63u}) {
    const double expected = d / std::cos(theta(u + 0.5));
    CHECK(depth.at(u, 16) == doctest::Approx(expected).epsilon(2e-5));
  }
  // The seen angle of the outermost columns, from their depth, is within
  // half a column's angle of hFOV/2 and matches eq. 3.2.
  const double seen0 = std::acos(d / depth.at(0, 16)), seen63 = std::acos(d / depth.at(63, 16));
  CHECK(seen0 == doctest::Approx(theta(0.5)).epsilon(1e-4));
  CHECK(seen63 == doctest::Approx(seen0).epsilon(1e-5));
  CHECK(hfov / 2 - seen0 > 0);
  CHECK(hfov / 2 - seen0 < (theta(0.0) - theta(1.0)));
}

TEST_CASE("camera: bad input throws sensorcl::Error") {
  const auto make = [](CameraParams p) { return Camera("bad", Mount{}, SensorTiming{}, p); };
  CameraParams p;
  p.width = 0;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.height = 40000;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.supersample = 0;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.supersample = 17;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.width = 4096;
  p.supersample = 16;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.lens.hfov = 0;
  CHECK_THROWS_AS(make(p), Error);
  p.lens.hfov = M_PI;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.lens = {.model = LensModel::FovLens, .hfov = 2.5};
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.lights.assign(5, Light::directional({0, 0, -1}, {1, 1, 1}));
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.lights.push_back(Light::directional({0, 0, 0}, {1, 1, 1}));
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.max_range = 0;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.ambient = {-1, 0, 0};
  CHECK_THROWS_AS(make(p), Error);
  CHECK_NOTHROW(make(CameraParams{}));
}
