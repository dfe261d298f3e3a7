// Camera motion blur (sensors/camera.hpp): over an exposure (timing window
// > 0) the samples of each pixel spread over it, meeting moving instances
// and the moving sensor at their poses of each sample's moment.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "tests/camera_support.hpp"

using namespace sensorcl;

namespace {

// Image: 32 x 24, pinhole hFOV 0.5, looking along +x; a wall 10 m ahead.
constexpr uint32_t kW = 32, kH = 24;
constexpr double kHfov = 0.5, kDepth = 10.0;
const double kF = (kW / 2.0) / std::tan(kHfov / 2);

CameraParams blur_params() {
  CameraParams p;
  p.width = kW;
  p.height = kH;
  p.lens.hfov = kHfov;
  p.supersample = 4;
  p.ambient = {1, 1, 1};
  p.sky = {0, 0, 0};
  return p;
}

// Sensor-frame y of the wall plane point seen at image column px.
double y_of_column(double px) { return -(px - kW / 2.0) * kDepth / kF; }

// A wall covering image columns px < e (its right edge at sensor y = y_edge),
// albedo 1; 1 mm thin, so that its side face covers no sample.
Mesh wall() { return test::coloured(make_box({0.0005f, 20.0f, 20.0f}), {1, 1, 1}); }
Pose wall_pose(double y_edge) {
  Pose p;
  p.position = {kDepth + 0.0005, y_edge + 20.0, 0};
  return p;
}

// Coverage of pixel column i (spanning [i, i + 1]) by a wall whose edge moves
// linearly from column e0 to e1 over the exposure, averaged over time:
// (1 / (e1 - e0)) integral of clamp(e - i, 0, 1) de.
double ramp(double i, double e0, double e1) {
  const auto G = [](double x) { return x < 0 ? 0.0 : (x < 1 ? 0.5 * x * x : x - 0.5); };
  return (G(e1 - i) - G(e0 - i)) / (e1 - e0);
}

// Mean colour (red) of each column over all rows.
std::vector<double> column_means(const Channel& color) {
  std::vector<double> m(color.width, 0.0);
  for (uint32_t v = 0; v < color.height; ++v)
    for (uint32_t u = 0; u < color.width; ++u) m[u] += color.at(u, v, 0) / color.height;
  return m;
}

}  // namespace

TEST_CASE("camera: a wall edge moving sideways during the exposure blurs into the analytic linear ramp") {
  const double e0 = 10.0, e1 = 18.0, window = 0.02;
  Scene scene;
  scene.add_instance(scene.add_mesh(wall(), "wall"));
  World world;
  const BodyId still = world.add_kinematic(Pose{}, ConstantVelocity{});
  // Image right is sensor -y: the edge moves from column e0 to e1.
  const double v = (y_of_column(e1) - y_of_column(e0)) / window;
  const BodyId mover = world.add_kinematic(wall_pose(y_of_column(e0)), ConstantVelocity{{0, v, 0}, {0, 0, 0}});
  auto cam = std::make_shared<Camera>("cam", Mount{still, Pose{}}, SensorTiming{.rate = 10, .window = window},
                                      blur_params());
  CHECK(cam->samples_window());
  const Frame f = test::render_frame(scene, world, cam, {{0, mover}});
  const Channel& color = test::channel(f, "color");
  REQUIRE(color.width == kW);
  const auto mean = column_means(color);
  double worst = 0;
  for (uint32_t i = 0; i < kW; ++i) {
    const double expected = ramp(i, e0, e1);
    worst = std::max(worst, std::abs(mean[i] - expected));
    CHECK(std::abs(mean[i] - expected) < 0.03);
    if (i < e0 - 1) CHECK(mean[i] == doctest::Approx(1.0));  // always covered
    if (i >= e1) CHECK(mean[i] == 0.0);                          // never covered
  }
  MESSAGE("worst column error vs the analytic ramp: " << worst);
  // Inside the ramp every pixel of a column is a fraction strictly between 0 and 1.
  for (uint32_t v = 0; v < kH; ++v) {
    CHECK(color.at(13, v, 0) > 0.0f);
    CHECK(color.at(13, v, 0) < 1.0f);
  }
  // The same frame again: the same bytes (sample times come from Philox).
  World again;
  const BodyId still2 = again.add_kinematic(Pose{}, ConstantVelocity{});
  const BodyId mover2 = again.add_kinematic(wall_pose(y_of_column(e0)), ConstantVelocity{{0, v, 0}, {0, 0, 0}});
  auto cam2 = std::make_shared<Camera>("cam", Mount{still2, Pose{}}, SensorTiming{.rate = 10, .window = window},
                                       blur_params());
  const Frame g = test::render_frame(scene, again, cam2, {{0, mover2}});
  CHECK(std::ranges::equal(test::channel(g, "color").floats(), color.floats()));
}

TEST_CASE("camera: without an exposure window the moving edge is sharp") {
  const double e0 = 10.0, e1 = 18.0;
  Scene scene;
  scene.add_instance(scene.add_mesh(wall(), "wall"));
  World world;
  const BodyId still = world.add_kinematic(Pose{}, ConstantVelocity{});
  const double v = (y_of_column(e1) - y_of_column(e0)) / 0.02;
  const BodyId mover = world.add_kinematic(wall_pose(y_of_column(e0)), ConstantVelocity{{0, v, 0}, {0, 0, 0}});
  auto cam = std::make_shared<Camera>("cam", Mount{still, Pose{}}, SensorTiming{.rate = 10}, blur_params());
  CHECK_FALSE(cam->samples_window());
  const Frame f = test::render_frame(scene, world, cam, {{0, mover}});
  const Channel& color = test::channel(f, "color");
  for (uint32_t v2 = 0; v2 < kH; ++v2)
    for (uint32_t u = 0; u < kW; ++u) CHECK(color.at(u, v2, 0) == (u < e0 ? 1.0f : 0.0f));
}

TEST_CASE("camera: a camera moving over a static scene blurs by its own motion") {
  // The camera slides left (+y) by the distance that moves the static edge
  // from column e0 to e1 in the image; depth comes from the middle sample.
  const double e0 = 6.0, e1 = 20.0, window = 0.05;
  Scene scene;
  const Eigen::Vector3d centre = wall_pose(y_of_column(e0)).position;
  scene.add_instance(scene.add_mesh(wall(), "wall"), test::at(float(centre.x()), float(centre.y()), float(centre.z())));
  World world;
  const double v = (y_of_column(e0) - y_of_column(e1)) / window;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{0, v, 0}, {0, 0, 0}});
  auto cam = std::make_shared<Camera>("cam", Mount{body, Pose{}}, SensorTiming{.rate = 10, .window = window},
                                      blur_params());
  const Frame f = test::render_frame(scene, world, cam);
  const auto mean = column_means(test::channel(f, "color"));
  for (uint32_t i = 0; i < kW; ++i)
    CHECK(std::abs(mean[i] - ramp(i, e0, e1)) < 0.03);
  // Depth on the wall stays the plane's: the camera only slides along it.
  const Channel& depth = test::channel(f, "depth");
  const double a = (2.625 - kW / 2.0) / kF, b = (12.625 - kH / 2.0) / kF;  // sub-sample (2, 2) of 4 x 4
  CHECK(depth.at(2, 12) == doctest::Approx(kDepth * std::sqrt(1 + a * a + b * b)).epsilon(1e-5));
}

TEST_CASE("camera: a wall turning during the exposure is shaded by its normal at each sample's moment") {
  // The wall yaws by T = 0.25 rad about its centre on the optical axis, lit at
  // 60 degrees: cos(incidence) = cos(60 deg + yaw(t)) falls from 0.50 to 0.28.
  // Each pixel averages its 16 stratified sample times, so it reads the time
  // mean of cos; at the window's start only it would read 0.5 everywhere.
  const double window = 0.05, spin = 5.0, alpha = M_PI / 3, half = 0.5 * spin * window;
  Scene scene;
  scene.add_instance(scene.add_mesh(wall(), "wall"));
  World world;
  const BodyId still = world.add_kinematic(Pose{}, ConstantVelocity{});
  const BodyId turner = world.add_kinematic(wall_pose(-20.0), ConstantVelocity{{0, 0, 0}, {0, 0, spin}});
  CameraParams p = blur_params();
  p.ambient = {0, 0, 0};
  const Eigen::Vector3d to_light(-std::cos(alpha), std::sin(alpha), 0);
  p.lights.push_back(Light::directional(-to_light, {1, 1, 1}));
  auto cam = std::make_shared<Camera>("cam", Mount{still, Pose{}}, SensorTiming{.rate = 10, .window = window}, p);
  const Frame f = test::render_frame(scene, world, cam, {{0, turner}});
  const Channel& color = test::channel(f, "color");
  // The time mean of cos(alpha + yaw) with the window's normalised-lerp yaw
  // (kernels/pose.h): 2 atan2(f sin(T/2), 1 - f + f cos(T/2)).
  const int steps = 100000;
  double expected = 0;
  for (int k = 0; k < steps; ++k) {
    const double s = (k + 0.5) / steps;
    expected += std::cos(alpha + 2 * std::atan2(s * std::sin(half), 1 - s + s * std::cos(half))) / steps;
  }
  double mean = 0;
  for (uint32_t v = 0; v < kH; ++v)
    for (uint32_t u = 0; u < kW; ++u) {
      // One sample per sixteenth of the window: within 1/32 of the slope 0.25.
      CHECK(std::abs(color.at(u, v, 0) - expected) < 0.01);
      mean += color.at(u, v, 0) / (kW * kH);
    }
  CHECK(mean == doctest::Approx(expected).epsilon(1e-3));
  CHECK(std::abs(expected - 0.5) > 0.05);
}
