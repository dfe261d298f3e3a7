// The magnetometer: the documented default field (WMM2025, Natick MA) in the
// sensor frame for level, yawed and tilted sensors; heading from the
// horizontal components; white noise; window and lag semantics;
// GeographicLib's MagneticModel only when its data is installed; bad input.
#include <doctest/doctest.h>

#include <cmath>
#include <numeric>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/magnetometer.hpp"
#include "tests/support.hpp"
#include "tests/timing_check.hpp"

using namespace sensorcl;

namespace {

constexpr double kPi = 3.14159265358979323846;
// The default: north, east, down in nT.
constexpr double kN = 20139e-9, kE = -4905e-9, kD = 46532e-9;

Eigen::Vector3d vec3(const Frame& f, const char* name) {
  const Channel* c = f.find(name);
  REQUIRE(c);
  REQUIRE(c->floats().size() == 3);
  return {c->floats()[0], c->floats()[1], c->floats()[2]};
}

std::vector<Frame> record(const Pose& body_pose, const ConstantVelocity& v, const Pose& mount, double seconds,
                          MagnetometerParams params = {}, SensorTiming timing = {.rate = 10}) {
  World world;
  const BodyId body = world.add_kinematic(body_pose, v);
  Scene scene;
  SensorManager manager(scene, world, test::devices());
  auto mag = std::make_shared<Magnetometer>("mag", Mount{body, mount}, timing, params);
  manager.add_sensor(mag);
  manager.update();
  for (long long i = 0, n = std::llround(seconds / 0.01); i < n; ++i) {
    world.step(0.01);
    manager.update();
  }
  manager.flush();
  std::vector<Frame> out;
  while (auto f = mag->output().pop()) out.push_back(std::move(*f));
  return out;
}

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

void check_near(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol) {
  CAPTURE(got.transpose());
  CAPTURE(want.transpose());
  CHECK((got - want).cwiseAbs().maxCoeff() <= tol);
}

}  // namespace

TEST_CASE("magnetometer: a level sensor reads the default field in east-north-up; rotations rotate it") {
  // Tolerance 1e-11 T: the field (~5e-5 T) is stored in floats (ulp ~4e-12 T).
  SUBCASE("level, body x east: (B_e, B_n, -B_d)") {
    for (const auto& f : record(Pose{}, {}, Pose{}, 0.3)) check_near(vec3(f, "field"), {kE, kN, -kD}, 1e-11);
  }
  SUBCASE("yawed 90 deg (x north, y west): (B_n, -B_e, -B_d)") {
    for (const auto& f : record(Pose{{0, 0, 0}, about({0, 0, 1}, kPi / 2)}, {}, Pose{}, 0.3))
      check_near(vec3(f, "field"), {kN, -kE, -kD}, 1e-11);
  }
  SUBCASE("the mount rotation counts as well: mount rolled 180 deg about x, (B_e, -B_n, +B_d)") {
    for (const auto& f : record(Pose{}, {}, Pose{{0.5, 0, 0}, about({1, 0, 0}, kPi)}, 0.3))
      check_near(vec3(f, "field"), {kE, -kN, kD}, 1e-11);
  }
  SUBCASE("a level sensor turning about z gives its heading from the horizontal components") {
    // Yaw psi = w t (sensor x turned from east towards north): the reading is
    // Rz(psi)^T times the world field; turned back, it gives the declination.
    const double w = 0.5;
    const auto frames = record(Pose{}, {{0, 0, 0}, {0, 0, w}}, Pose{}, 4.0);
    REQUIRE(frames.size() == 41);
    for (const auto& f : frames) {
      const double psi = w * f.start;
      const Eigen::Vector3d world(kE, kN, -kD);
      const Eigen::Vector3d want = about({0, 0, 1}, psi).conjugate() * world;
      check_near(vec3(f, "field"), want, 1e-11);
      // Declination: the field points east of north by atan2(B_e, B_n) = -13.69 deg.
      const Eigen::Vector3d got = about({0, 0, 1}, psi) * vec3(f, "field");
      CHECK(std::atan2(got.x(), got.y()) * 180 / kPi == doctest::Approx(-13.69).epsilon(1e-3));
    }
  }
}

TEST_CASE("magnetometer: white noise has the sigma asked for; the magnitude is the WMM value") {
  MagnetometerParams p;
  p.noise.noise.noise_stddev = Eigen::Vector3d::Constant(2e-7);  // 200 nT
  // 20000 frames: sigma to 3% is 6 standard errors (1 / sqrt(2 N) = 0.5%).
  auto frames = record(Pose{}, {}, Pose{}, 2000.0, p);
  // World time is a sum of 0.01 s steps; after 2e5 of them it may end a
  // hair short of 2000 s and miss the last frame.
  REQUIRE(frames.size() >= 20000);
  frames.resize(20000);
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v;
    for (const auto& f : frames) v.push_back(vec3(f, "field")[a]);
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
    double ss = 0;
    for (double x : v) ss += (x - mean) * (x - mean);
    CHECK(std::sqrt(ss / double(v.size() - 1)) == doctest::Approx(2e-7).epsilon(0.03));
    const double want = Eigen::Vector3d(kE, kN, -kD)[a];
    CHECK(std::abs(mean - want) <= 5 * 2e-7 / std::sqrt(20000.0));
  }
  // |B| of the documented default (WMM2025 at Natick, 1000 m, 2028-07-04): 50940 nT.
  CHECK(vec3(frames[0], "field_true").norm() == doctest::Approx(50940e-9).epsilon(2e-4));
}

TEST_CASE("magnetometer: a frame becomes readable exactly at start + window + lag") {
  test::check_timing_rule(Scene{}, [](BodyId body, SensorTiming timing) {
    return std::make_shared<Magnetometer>("mag", Mount{body, Pose{}}, timing, MagnetometerParams{});
  });
}

TEST_CASE("magnetometer: GeographicLib's MagneticModel is used only when its data is installed, and says so") {
  MagnetometerParams p;
  p.model = "wmm2025";
  if (!magnetic_model_available(p.model)) {
    MESSAGE("GeographicLib magnetic model wmm2025 is not installed here: checking the error");
    try {
      Magnetometer m("mag", Mount{0, Pose{}}, {.rate = 10}, p);
      FAIL("no throw");
    } catch (const Error& e) {
      CHECK(std::string(e.what()).find("not installed") != std::string::npos);
      CHECK(std::string(e.what()).find("wmm2025") != std::string::npos);
    }
  } else {
    const Magnetometer m("mag", Mount{0, Pose{}}, {.rate = 10}, p);
    // The model at the default's place and date: the documented constant.
    check_near(m.field_world(), {kE, kN, -kD}, 20e-9);
  }
  CHECK_FALSE(magnetic_model_available("no-such-model"));
}

TEST_CASE("magnetometer: bad input is a sensorcl::Error") {
  const Mount m{0, Pose{}};
  auto make = [&](MagnetometerParams p, SensorTiming t = {.rate = 10}) { return Magnetometer("mag", m, t, p); };
  MagnetometerParams p;
  CHECK_NOTHROW(make(p));
  p.noise.noise.noise_stddev.x() = -1e-7;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.noise.noise.random_walk_time = -1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.field_ned.x() = INFINITY;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.model = "wmm2025";
  p.latitude = 95;
  CHECK_THROWS_AS(make(p), Error);
  CHECK_THROWS_AS(make({}, {.rate = 10, .window = 0.5}), Error);
}
