// The shaded camera (sensors/camera.hpp): projection through the lens,
// shading and shadows, supersampled coverage, depth, sky, FOV lens edges,
// Brown-Conrady and equidistant lenses against double-precision references
// written here from the definitions in kernels/lens.h, bad input.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "tests/camera_support.hpp"
#include "tests/smooth_triangle.hpp"

using namespace sensorcl;

using test::at;
using test::channel;
using test::coloured;
using test::looking_down;
using test::render;

namespace {

// --- Independent lens references (double precision) --------------------------
// From the definitions in kernels/lens.h and sensors/lens.hpp: principal
// point (w/2, h/2), square pixels, pixel centres at +0.5, a = (px - cx) / fx
// right and b = (py - cy) / fy down; the sensor frame is x forward, y left,
// z up, so an optical-frame ray (1, x, y) is the sensor ray (1, -x, -y).

// Brown-Conrady (OpenCV) forward model: undistorted (x, y) -> distorted.
struct BrownConrady {
  double k1, k2, k3, p1, p2;
  std::array<double, 2> distort(double x, double y) const {
    const double r2 = x * x + y * y;
    const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
    return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x), y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
  }
  // The undistorted point whose distortion is (a, b): Newton's method on
  // distort(x, y) - (a, b) with a central-difference Jacobian, to 1e-15.
  std::array<double, 2> undistort(double a, double b) const {
    double x = a, y = b;
    for (int it = 0; it < 100; ++it) {
      const auto d = distort(x, y);
      const double ex = d[0] - a, ey = d[1] - b;
      if (std::hypot(ex, ey) < 1e-15) break;
      const double h = 1e-7;
      const auto dxp = distort(x + h, y), dxm = distort(x - h, y), dyp = distort(x, y + h), dym = distort(x, y - h);
      const double j11 = (dxp[0] - dxm[0]) / (2 * h), j21 = (dxp[1] - dxm[1]) / (2 * h);
      const double j12 = (dyp[0] - dym[0]) / (2 * h), j22 = (dyp[1] - dym[1]) / (2 * h);
      const double det = j11 * j22 - j12 * j21;
      REQUIRE(det > 0);
      x -= (j22 * ex - j12 * ey) / det;
      y -= (j11 * ey - j21 * ex) / det;
    }
    const auto d = distort(x, y);
    REQUIRE(std::hypot(d[0] - a, d[1] - b) < 1e-12);
    return {x, y};
  }
};

// The sensor-frame ray (not unit) of image point (px, py) of a Brown-Conrady
// lens with f = (w/2) / tan(hfov/2) and the principal point at the centre
// (the calibration brown_conrady_lens() sets).
Eigen::Vector3d brown_conrady_ray(const BrownConrady& lens, double hfov, double w, double h, double px, double py) {
  const double f = 0.5 * w / std::tan(0.5 * hfov);
  const auto u = lens.undistort((px - 0.5 * w) / f, (py - 0.5 * h) / f);
  return {1.0, -u[0], -u[1]};
}

// That lens as a calibration (OpenCV's pixel centres: the image centre is
// ((w - 1) / 2, (h - 1) / 2)).
LensConfig brown_conrady_lens(const BrownConrady& bc, double hfov, double w, double h) {
  const double f = 0.5 * w / std::tan(0.5 * hfov);
  return {.model = LensModel::BrownConrady, .k1 = bc.k1, .k2 = bc.k2, .k3 = bc.k3, .p1 = bc.p1, .p2 = bc.p2,
          .calibration = Calibration{f, f, 0.5 * w - 0.5, 0.5 * h - 0.5}};
}

// The unit sensor-frame ray of image point (px, py) of the equidistant
// fisheye r = f theta, f = w / hfov px per radian.
Eigen::Vector3d equidistant_ray(double hfov, double w, double h, double px, double py) {
  const double f = w / hfov;
  const double a = (px - 0.5 * w) / f, b = (py - 0.5 * h) / f;
  const double theta = std::hypot(a, b);
  if (theta == 0) return {1, 0, 0};
  return {std::cos(theta), -std::sin(theta) * a / theta, -std::sin(theta) * b / theta};
}

// A closed room around the origin made of slabs whose inner faces are the
// planes x = front, x = -back, y = left, y = -right, z = top, z = -bottom.
// The side walls are split at x = 0 into a front and a back half, so a
// side-wall hit says whether the ray went forwards or backwards.
struct Room {
  double front = 3.0, back = 0.6, left = 2.5, right = 4.0, top = 3.0, bottom = 1.5;
  enum Wall { Front, Back, LeftFront, LeftBack, RightFront, RightBack, Top, Bottom, Count };
  std::array<float, Count> instance{};

  // Adds the slabs (0.2 m thick, 1 m past the room's edges) to `scene`.
  void build(Scene& scene) {
    const float cy = float(left - right) / 2, cz = float(top - bottom) / 2, cx = float(front - back) / 2;
    const float hy = float(left + right) / 2 + 1, hz = float(top + bottom) / 2 + 1, hx = float(front + back) / 2 + 1;
    const float fx = float(front + 1) / 2, bx = float(back + 1) / 2;  // half lengths of the side halves
    const auto slab = [&](Wall wall, Eigen::Vector3f half, Eigen::Vector3f centre) {
      const MeshId mesh = scene.add_mesh(make_box(half), "wall");
      instance[wall] = float(scene.add_instance(mesh, at(centre.x(), centre.y(), centre.z())));
    };
    slab(Front, {0.1f, hy, hz}, {float(front) + 0.1f, cy, cz});
    slab(Back, {0.1f, hy, hz}, {-float(back) - 0.1f, cy, cz});
    slab(LeftFront, {fx, 0.1f, hz}, {fx, float(left) + 0.1f, cz});
    slab(LeftBack, {bx, 0.1f, hz}, {-bx, float(left) + 0.1f, cz});
    slab(RightFront, {fx, 0.1f, hz}, {fx, -float(right) - 0.1f, cz});
    slab(RightBack, {bx, 0.1f, hz}, {-bx, -float(right) - 0.1f, cz});
    slab(Top, {hx, hy, 0.1f}, {cx, cy, float(top) + 0.1f});
    slab(Bottom, {hx, hy, 0.1f}, {cx, cy, -float(bottom) - 0.1f});
  }
  // Distance along the unit ray d from the origin to the room's surface, and
  // the wall hit; `margin` is the relative gap to the second-nearest wall.
  struct Hit {
    double t;
    Wall wall;
    double margin;
  };
  Hit trace(const Eigen::Vector3d& d) const {
    std::vector<std::pair<double, Wall>> hits;
    const double inf = std::numeric_limits<double>::infinity();
    const double tx = d.x() > 0 ? front / d.x() : d.x() < 0 ? back / -d.x() : inf;
    const double ty = d.y() > 0 ? left / d.y() : d.y() < 0 ? right / -d.y() : inf;
    const double tz = d.z() > 0 ? top / d.z() : d.z() < 0 ? bottom / -d.z() : inf;
    hits.push_back({tx, d.x() > 0 ? Front : Back});
    const bool forwards = d.x() >= 0;  // the side hit is at x = ty d.x
    hits.push_back({ty, d.y() > 0 ? (forwards ? LeftFront : LeftBack) : (forwards ? RightFront : RightBack)});
    hits.push_back({tz, d.z() > 0 ? Top : Bottom});
    std::sort(hits.begin(), hits.end(), [](const auto& p, const auto& q) { return p.first < q.first; });
    // A side hit near x = 0 is at the seam of its two halves: ambiguous too.
    double margin = (hits[1].first - hits[0].first) / hits[0].first;
    if (hits[0].second != Front && hits[0].second != Back && hits[0].second != Top && hits[0].second != Bottom)
      margin = std::min(margin, std::abs(d.x()));
    return {hits[0].first, hits[0].second, margin};
  }
};

}  // namespace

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
      if (inst.at<uint32_t>(u, v) == 0u) {
        su += u + 0.5, sv += v + 0.5, ++n;
        CHECK(std::abs(u + 0.5 - uv.x()) < 2.5);
        CHECK(std::abs(v + 0.5 - uv.y()) < 2.5);
      } else {
        CHECK(inst.at<uint32_t>(u, v) == kNoId);
      }
  REQUIRE(n > 0);
  CHECK(std::abs(su / n - uv.x()) < 1.0);
  CHECK(std::abs(sv / n - uv.y()) < 1.0);
  CHECK(inst.at<uint32_t>(uint32_t(uv.x()), uint32_t(uv.y())) == 0u);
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
      if (inst.at<uint32_t>(u, v) != 0u) continue;  // the ground only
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
      CHECK(gi.at<uint32_t>(u, v) == kNoId);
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

TEST_CASE("camera: Brown-Conrady - small boxes at known points show up where project() puts them, at their distance") {
  // Barrel distortion with tangential terms; 64 x 48 px, hfov 1.2 rad.
  const BrownConrady bc{-0.1, 0.01, -0.001, 0.006, -0.005};
  const double hfov = 1.2, w = 64, h = 48;
  CameraParams p;
  p.width = 64;
  p.height = 48;
  p.lens = brown_conrady_lens(bc, hfov, w, h);
  p.ambient = {1, 1, 1};
  Camera cam("probe", Mount{}, SensorTiming{}, p);
  const double f = 0.5 * w / std::tan(0.5 * hfov);
  // Each box's front face (the plane x = X, facing the camera) is centred on
  // the point P on the ray of a chosen pixel centre (reference inverse), so
  // that pixel sees the box at distance |P|.
  struct Target {
    uint32_t u, v;
    double x;  // m, distance of the front face along the optical axis
  };
  const Target targets[] = {{32, 24, 6.0}, {3, 2, 4.0}, {60, 45, 5.0}, {2, 45, 7.0}, {58, 4, 4.5}, {20, 30, 8.0}};
  Scene scene;
  std::vector<Eigen::Vector3d> points;
  std::vector<float> ids;
  const float half = 0.12f;  // m: ~1 px at these distances, ~0.8 px at the corners
  for (const Target& t : targets) {
    const Eigen::Vector3d P = t.x * brown_conrady_ray(bc, hfov, w, h, t.u + 0.5, t.v + 0.5);
    points.push_back(P);
    ids.push_back(float(scene.add_instance(scene.add_mesh(make_box({half, half, half}), "box"),
                                           at(float(P.x()) + half, float(P.y()), float(P.z())))));
  }
  const Frame fr = render(scene, p);
  const Channel& inst = channel(fr, "instance");
  const Channel& depth = channel(fr, "depth");
  REQUIRE(inst.width == 64);
  REQUIRE(inst.height == 48);
  for (size_t i = 0; i < points.size(); ++i) {
    CAPTURE(i);
    const Target& t = targets[i];
    const Eigen::Vector3d& P = points[i];
    // project() (kernels/lens.h, float) agrees with the reference inverse.
    const Eigen::Vector2d uv = cam.project(P);
    CHECK(std::abs(uv.x() - (t.u + 0.5)) < 1e-4);
    CHECK(std::abs(uv.y() - (t.v + 0.5)) < 1e-4);
    const uint32_t u = uint32_t(uv.x()), v = uint32_t(uv.y());
    CHECK(u == t.u);
    CHECK(v == t.v);
    CHECK(inst.at<uint32_t>(u, v) == ids[i]);
    CHECK(depth.at(u, v) == doctest::Approx(P.norm()).epsilon(1e-5));
    // Not a pinhole in disguise: near the corners (targets 1..4) the
    // pinhole image of P falls in another pixel.
    if (i >= 1 && i <= 4) {
      const double pu = 0.5 * w + f * (-P.y() / P.x()), pv = 0.5 * h + f * (-P.z() / P.x());
      CHECK((uint32_t(pu) != t.u || uint32_t(pv) != t.v));
    }
  }
  // Every box is seen, and only around its own pixel.
  for (uint32_t v = 0; v < inst.height; ++v)
    for (uint32_t u = 0; u < inst.width; ++u) {
      const uint32_t id = inst.at<uint32_t>(u, v);
      if (id == kNoId) continue;
      const auto k = size_t(std::find(ids.begin(), ids.end(), float(id)) - ids.begin());
      REQUIRE(k < ids.size());
      CHECK(std::abs(double(u) - targets[k].u) <= 2);
      CHECK(std::abs(double(v) - targets[k].v) <= 2);
    }
}

TEST_CASE("camera: Brown-Conrady - the depth of a wall at every pixel is the reference ray's (Newton inverse, double)") {
  const double d = 6.0, hfov = 1.2, w = 64, h = 48;
  Scene scene;
  scene.add_instance(scene.add_mesh(make_box({0.5f, 100.0f, 100.0f}), "wall"), at(float(d) + 0.5f, 0, 0));
  const BrownConrady lenses[] = {{-0.1, 0.01, -0.001, 0.006, -0.005},  // barrel, tangential
                                 {0.12, 0.03, 0.0, -0.004, 0.002}};    // pincushion
  for (const BrownConrady& bc : lenses) {
    CAPTURE(bc.k1);
    CameraParams p;
    p.width = 64;
    p.height = 48;
    p.lens = brown_conrady_lens(bc, hfov, w, h);
    const Frame fr = render(scene, p);
    const Channel& depth = channel(fr, "depth");
    REQUIRE(depth.width == 64);
    REQUIRE(depth.height == 48);
    const double f = 0.5 * w / std::tan(0.5 * hfov);
    double largest_distortion = 0;
    for (uint32_t v = 0; v < depth.height; ++v)
      for (uint32_t u = 0; u < depth.width; ++u) {
        CAPTURE(u);
        CAPTURE(v);
        const Eigen::Vector3d ray = brown_conrady_ray(bc, hfov, w, h, u + 0.5, v + 0.5);
        const double expected = d * ray.norm();  // the plane x = d along (1, -x, -y)
        CHECK(depth.at(u, v) == doctest::Approx(expected).epsilon(1e-5));
        const double a = (u + 0.5 - 0.5 * w) / f, b = (v + 0.5 - 0.5 * h) / f;
        largest_distortion = std::max(largest_distortion, std::abs(d * std::sqrt(1 + a * a + b * b) / expected - 1));
      }
    // The test tells the lens from a pinhole: the corners differ by percent.
    CHECK(largest_distortion > 0.02);
  }
}

TEST_CASE("camera: equidistant fisheye (206 deg) - a pixel at radius r sees theta = r / f, the edges +-hFOV/2") {
  // 64 x 33 px (row 16 is on the principal point's row), hfov 3.6 rad:
  // f = 64 / 3.6 px/rad; the corners look 2.03 rad off the axis.
  const double hfov = 3.6, w = 64, h = 33, f = w / hfov;
  Room room;
  Scene scene;
  room.build(scene);
  CameraParams p;
  p.width = 64;
  p.height = 33;
  p.lens = {.model = LensModel::Equidistant, .hfov = hfov};
  const Frame fr = render(scene, p);
  const Channel& depth = channel(fr, "depth");
  const Channel& inst = channel(fr, "instance");
  REQUIRE(depth.width == 64);
  REQUIRE(depth.height == 33);
  Camera cam("probe", Mount{}, SensorTiming{}, p);
  CHECK(cam.intrinsics().fx() == doctest::Approx(f));

  // Every pixel: the reference ray meets the room at the measured depth, on
  // the wall the instance channel names.
  int checked = 0, behind = 0;
  for (uint32_t v = 0; v < depth.height; ++v)
    for (uint32_t u = 0; u < depth.width; ++u) {
      CAPTURE(u);
      CAPTURE(v);
      const Eigen::Vector3d d = equidistant_ray(hfov, w, h, u + 0.5, v + 0.5);
      const Room::Hit hit = room.trace(d);
      CHECK(depth.at(u, v) == doctest::Approx(hit.t).epsilon(1e-5));
      if (hit.margin > 1e-3) {
        CHECK(inst.at<uint32_t>(u, v) == room.instance[hit.wall]);
        ++checked;
      }
      // The angle off the axis, measured: cos(theta) = +-X / depth on the
      // front and back walls; the reference is theta = r / f.
      const double theta = std::hypot(u + 0.5 - 0.5 * w, v + 0.5 - 0.5 * h) / f;
      const uint32_t id = inst.at<uint32_t>(u, v);
      if (id == room.instance[Room::Front])
        CHECK(std::acos(room.front / depth.at(u, v)) == doctest::Approx(theta).epsilon(1e-4));
      if (id == room.instance[Room::Back]) {
        CHECK(M_PI - std::acos(room.back / depth.at(u, v)) == doctest::Approx(theta).epsilon(1e-4));
        ++behind;
      }
    }
  CHECK(checked > 64 * 33 * 9 / 10);
  CHECK(behind > 0);  // more than 90 degrees off the axis

  // The principal row: rays in the horizontal plane at theta = |px - cx| / f,
  // measured from the depth on whichever wall they hit (the split side
  // walls tell forwards from backwards).
  const uint32_t row = 16;
  const auto seen = [&](uint32_t u) {
    const double t = depth.at(u, row);
    const uint32_t id = inst.at<uint32_t>(u, row);
    if (id == room.instance[Room::Front]) return std::acos(room.front / t);
    if (id == room.instance[Room::Back]) return M_PI - std::acos(room.back / t);
    if (id == room.instance[Room::LeftFront]) return std::asin(room.left / t);
    if (id == room.instance[Room::RightFront]) return std::asin(room.right / t);
    if (id == room.instance[Room::LeftBack]) return M_PI - std::asin(room.left / t);
    if (id == room.instance[Room::RightBack]) return M_PI - std::asin(room.right / t);
    FAIL("the principal row hit the floor or ceiling at column " << u);
    return 0.0;
  };
  for (uint32_t u = 0; u < 64; ++u) {
    CAPTURE(u);
    CHECK(seen(u) == doctest::Approx(std::abs(u + 0.5 - 32.0) / f).epsilon(1e-4));
  }
  // The image edges px = 0 and px = 64 are at hFOV/2 by definition; the
  // outermost columns' centres see half a column less, beyond 90 degrees.
  for (uint32_t u : {0u, 63u}) {
    CAPTURE(u);
    CHECK(seen(u) == doctest::Approx(hfov / 2 - 0.5 / f).epsilon(1e-4));
    CHECK(seen(u) > M_PI / 2);
    CHECK(hfov / 2 - seen(u) > 0);
    CHECK(hfov / 2 - seen(u) < 1 / f);
  }
  // Column 0 looks left and back onto the left wall's back half, column 63
  // right and back onto the back wall (the right wall is farther).
  CHECK(inst.at<uint32_t>(0, row) == room.instance[Room::LeftBack]);
  CHECK(inst.at<uint32_t>(63, row) == room.instance[Room::Back]);
}

TEST_CASE("camera: on a mesh with vertex normals shading and the normal channel use the interpolated normal") {
  // Lit at 60 degrees to the face normal, the face would read cos 60 = 0.5
  // everywhere; the vertex normals, tilted 20 degrees, vary it across the face.
  const test::SmoothTriangle triangle(10.0, 20.0 * M_PI / 180.0);
  Scene scene;
  scene.add_instance(scene.add_mesh(triangle.mesh, "smooth"));
  CameraParams p;
  p.width = 48;
  p.height = 48;
  p.lens.hfov = 1.4;
  p.ambient = {0, 0, 0};
  p.sky = {0, 0, 0};
  const Eigen::Vector3d to_light(-std::cos(M_PI / 3), std::sin(M_PI / 3), 0);
  p.lights.push_back(Light::directional(-to_light, {1, 1, 1}));
  const Frame f = render(scene, p);
  const Channel& color = channel(f, "color");
  const Channel& normal = channel(f, "normal");
  // The pinhole ray through a pixel centre, from project()'s own constants.
  Camera probe("probe", Mount{}, SensorTiming{}, p);
  const Eigen::Vector2d c = probe.project({1, 0, 0});
  const double fx = c.x() - probe.project({1, 1e-3, 0}).x(), fy = c.y() - probe.project({1, 0, 1e-3}).y();
  int checked = 0;
  for (uint32_t v = 0; v < p.height; ++v)
    for (uint32_t u = 0; u < p.width; ++u) {
      const Eigen::Vector3d ray(1, 1e-3 * (c.x() - (u + 0.5)) / fx, 1e-3 * (c.y() - (v + 0.5)) / fy);
      const auto n = triangle.normal_at(10.0 * ray);
      if (!n) continue;
      CAPTURE(u);
      CAPTURE(v);
      CHECK(color.at(u, v, 0) == doctest::Approx(std::max(0.0, n->dot(to_light))).epsilon(1e-4));
      for (int k = 0; k < 3; ++k) CHECK(normal.at(u, v, k) == doctest::Approx((*n)[k]).epsilon(1e-4));
      ++checked;
    }
  CHECK(checked > 200);
}

TEST_CASE("camera: channels - a camera writes only the channels asked for, each the same bytes as with all five") {
  Scene scene;
  scene.add_instance(scene.add_mesh(coloured(make_plane(100, 100), {0.6f, 0.4f, 0.2f}), "ground"));
  scene.add_instance(scene.add_mesh(make_box({0.3f, 0.3f, 0.05f}), "box"), at(0, 0, 1));
  const char* names[] = {"color", "depth", "normal", "instance", "class"};
  for (uint32_t s : {1u, 2u}) {
    CAPTURE(s);
    CameraParams p;
    p.width = 40;
    p.height = 30;
    p.supersample = s;
    p.lights.push_back(Light::directional({0.4, 0.1, -1}, {2, 2, 2}));
    p.ambient = {0.1, 0.1, 0.1};
    const Frame all = render(scene, p, looking_down(2.0));
    for (uint32_t outputs : {uint32_t(kCameraColor), uint32_t(kCameraDepth | kCameraInstance),
                             uint32_t(kCameraNormal), uint32_t(kCameraClass | kCameraColor)}) {
      CAPTURE(outputs);
      p.channels = outputs;
      const Frame some = render(scene, p, looking_down(2.0));
      size_t expected = 0;
      for (uint32_t i = 0; i < 5; ++i) {
        CAPTURE(names[i]);
        const Channel* c = some.find(names[i]);
        if (!(outputs & (1u << i))) {
          CHECK(c == nullptr);
          continue;
        }
        ++expected;
        REQUIRE(c != nullptr);
        const Channel& ref = channel(all, names[i]);
        CHECK(c->width == ref.width);
        CHECK(c->height == ref.height);
        CHECK(c->type() == ref.type());
        REQUIRE(c->byte_size() == ref.byte_size());
        CHECK(std::memcmp(c->data(), ref.data(), ref.byte_size()) == 0);
      }
      CHECK(some.channels.size() == expected);
    }
  }
  // Without colour no shadow rays are counted; an empty or unknown set is refused.
  CameraParams p;
  p.lights.push_back(Light::directional({0, 0, -1}, {1, 1, 1}));
  CHECK(Camera("c", Mount{}, SensorTiming{}, p).rays_per_frame() == 2ull * 640 * 360);
  p.channels = kCameraDepth;
  CHECK(Camera("c", Mount{}, SensorTiming{}, p).rays_per_frame() == 640ull * 360);
  p.channels = 0;
  CHECK_THROWS_WITH_AS(Camera("c", Mount{}, SensorTiming{}, p), doctest::Contains("channels"), Error);
  p.channels = 64;
  CHECK_THROWS_WITH_AS(Camera("c", Mount{}, SensorTiming{}, p), doctest::Contains("channels"), Error);
}
