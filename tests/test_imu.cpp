// The IMU (accelerometer + gyroscope) against analytic answers: gravity in
// the sensor frame for level and tilted mounts, centripetal and tangential
// lever-arm terms, linear acceleration, free fall; the noise model (white
// sigma, Allan deviation slopes of eq. 6.2's random walk); window and lag
// semantics as for ray-traced sensors; determinism; bad input.
#include <doctest/doctest.h>

#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "tests/support.hpp"
#include "tests/timing_check.hpp"

using namespace sensorcl;

namespace {

constexpr double kG = 9.81;
constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d vec3(const Frame& f, const char* name) {
  const Channel* c = f.find(name);
  REQUIRE(c);
  REQUIRE(c->floats().size() == 3);
  return {c->floats()[0], c->floats()[1], c->floats()[2]};
}

// Runs `seconds` of steps of dt, update() once before the first step (so
// that t = 0 is recorded) and after every step; then flush().
void run(World& world, SensorManager& manager, double seconds, double dt) {
  test::run_and_flush(world, manager, seconds, dt);
}
using test::frames_of;

// The IMU readings (channel `name`) of a sensor mounted with `mount` on a
// body moving along `trajectory`, at 100 Hz over `seconds`.
std::vector<Frame> record(const Trajectory& trajectory, const Pose& mount, double seconds, ImuParams params = {},
                          SensorTiming timing = {.rate = 100}, double dt = 0.01, uint64_t seed = 1) {
  World world;
  const BodyId body = world.add_kinematic(trajectory);
  Scene scene;
  SensorManager manager(scene, world, test::devices(), {.seed = seed});
  auto imu = std::make_shared<Imu>("imu", Mount{body, mount}, timing, params);
  manager.add_sensor(imu);
  run(world, manager, seconds, dt);
  return frames_of(*imu);
}

Trajectory still(const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return [q](double) { return Pose{Eigen::Vector3d::Zero(), q}; };
}

Pose mount_at(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return Pose{p, q};
}

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

void check_near(const Eigen::Vector3d& got, const Eigen::Vector3d& want, double tol) {
  CAPTURE(got.transpose());
  CAPTURE(want.transpose());
  CHECK((got - want).cwiseAbs().maxCoeff() <= tol);
}

using test::Stats;
using test::stats;

std::vector<double> axis(const std::vector<Frame>& frames, const char* name, int a) {
  std::vector<double> v;
  for (const auto& f : frames) v.push_back(vec3(f, name)[a]);
  return v;
}

}  // namespace

TEST_CASE("imu: at rest on a level table it reads +g on the sensor's z axis and no rotation") {
  const auto frames = record(still(), Pose{}, 1.0);
  REQUIRE(frames.size() == 101);  // k / 100 <= 1 s
  for (const auto& f : frames) {
    check_near(vec3(f, "accel"), {0, 0, kG}, 1e-5);
    check_near(vec3(f, "gyro"), {0, 0, 0}, 1e-9);
    check_near(vec3(f, "accel_true"), {0, 0, kG}, 1e-5);
  }
}

TEST_CASE("imu: a tilted mount or body sees gravity rotated into the sensor frame") {
  const double a = 30 * kPi / 180;
  const double s = kG * std::sin(a), c = kG * std::cos(a);
  SUBCASE("mount rolled 30 deg about x") {
    const auto f = record(still(), mount_at({0.3, -0.2, 0.5}, about({1, 0, 0}, a)), 0.1);
    // R^T (0, 0, g) with R = Rx(30 deg): (0, g sin 30, g cos 30). The lever
    // arm does not matter at rest.
    for (const auto& x : f) check_near(vec3(x, "accel"), {0, s, c}, 1e-5);
  }
  SUBCASE("body rolled 30 deg about x, level mount: the same") {
    const auto f = record(still(about({1, 0, 0}, a)), Pose{}, 0.1);
    for (const auto& x : f) check_near(vec3(x, "accel"), {0, s, c}, 1e-5);
  }
  SUBCASE("body yawed 90 deg and mount pitched 30 deg: body then mount") {
    // R = Rz(90) Ry(30); R^T (0, 0, g) = Ry(30)^T (0, 0, g) = (-g sin 30, 0, g cos 30).
    const auto f = record(still(about({0, 0, 1}, kPi / 2)), mount_at({1, 0, 0}, about({0, 1, 0}, a)), 0.1);
    for (const auto& x : f) check_near(vec3(x, "accel"), {-s, 0, c}, 1e-5);
  }
  SUBCASE("upside down: -g") {
    const auto f = record(still(about({1, 0, 0}, kPi)), Pose{}, 0.1);
    for (const auto& x : f) check_near(vec3(x, "accel"), {0, 0, -kG}, 1e-5);
  }
}

TEST_CASE("imu: a body spinning at w about z with the IMU at radius r reads centripetal w^2 r inwards and gyro w") {
  const double w = 2.0, r = 0.5;
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{0, 0, 0}, {0, 0, w}});
  Scene scene;
  SensorManager manager(scene, world, test::devices());
  // Sensor x radially outwards; and one turned 90 deg (x tangential, y inwards... see below).
  auto radial = std::make_shared<Imu>("radial", Mount{body, mount_at({r, 0, 0})}, SensorTiming{.rate = 50});
  auto turned =
      std::make_shared<Imu>("turned", Mount{body, mount_at({r, 0, 0}, about({0, 0, 1}, kPi / 2))}, SensorTiming{.rate = 50});
  manager.add_sensor(radial);
  manager.add_sensor(turned);
  run(world, manager, 2.0, 0.01);
  const auto a = frames_of(*radial), b = frames_of(*turned);
  REQUIRE(a.size() == 101);
  REQUIRE(b.size() == 101);
  for (size_t i = 0; i < a.size(); ++i) {
    // Towards the axis = sensor -x, whatever the body's angle by then.
    check_near(vec3(a[i], "accel"), {-w * w * r, 0, kG}, 1e-5);
    check_near(vec3(a[i], "gyro"), {0, 0, w}, 1e-6);
    // Sensor x = body y, sensor y = body -x: the inward pull reads +y.
    check_near(vec3(b[i], "accel"), {0, w * w * r, kG}, 1e-5);
    check_near(vec3(b[i], "gyro"), {0, 0, w}, 1e-6);
  }
}

TEST_CASE("imu: angular acceleration adds the tangential term alpha x r") {
  // yaw(t) = alpha t^2 / 2: w = alpha t, alpha constant; mount at r on body x.
  const double alpha = 1.5, r = 0.4;
  Trajectory spin_up = [alpha](double t) { return Pose{Eigen::Vector3d::Zero(), about({0, 0, 1}, 0.5 * alpha * t * t)}; };
  const auto frames = record(spin_up, mount_at({r, 0, 0}), 1.0, {}, {.rate = 10});
  REQUIRE(frames.size() == 11);
  for (const auto& f : frames) {
    const double t = f.start, wz = alpha * t;
    CAPTURE(t);
    // Body frame: centripetal -w^2 r along x, tangential alpha r along y.
    // Central differences (h = 2^-13 s) are exact for this polynomial motion
    // up to rounding (~1e-5 m/s^2, dynamics.hpp).
    check_near(vec3(f, "accel"), {-wz * wz * r, alpha * r, kG}, 1e-4);
    check_near(vec3(f, "gyro"), {0, 0, wz}, 1e-5);
  }
}

TEST_CASE("imu: a body accelerating at a reads a (plus the gravity reaction), in the sensor frame") {
  const double acc = 2.5;
  SUBCASE("level body, accelerating along world x") {
    Trajectory t = [acc](double s) { return Pose{{0.5 * acc * s * s, 0, 0}, Eigen::Quaterniond::Identity()}; };
    for (const auto& f : record(t, Pose{}, 1.0, {}, {.rate = 10})) check_near(vec3(f, "accel"), {acc, 0, kG}, 1e-4);
  }
  SUBCASE("body yawed 90 deg: world x is body -y") {
    const auto q = about({0, 0, 1}, kPi / 2);
    Trajectory t = [acc, q](double s) { return Pose{{0.5 * acc * s * s, 0, 0}, q}; };
    for (const auto& f : record(t, Pose{}, 1.0, {}, {.rate = 10})) check_near(vec3(f, "accel"), {0, -acc, kG}, 1e-4);
  }
  SUBCASE("a rigid body in free fall reads zero") {
    World world;
    RigidBodyParams p;
    p.initial.pose.orientation = about({1, 1, 0}, 0.7);
    p.initial.angular_velocity = {0.0, 0.0, 0.0};
    const BodyId body = world.add_body(p);
    Scene scene;
    SensorManager manager(scene, world, test::devices());
    auto imu = std::make_shared<Imu>("imu", Mount{body, mount_at({0.2, 0, 0})}, SensorTiming{.rate = 10});
    manager.add_sensor(imu);
    world.step(0.01);  // accelerations are set by the first step
    manager.update();
    for (int i = 0; i < 100; ++i) {
      world.step(0.01);
      manager.update();
    }
    manager.flush();
    const auto frames = frames_of(*imu);
    REQUIRE(frames.size() >= 10);
    for (const auto& f : frames) check_near(vec3(f, "accel"), {0, 0, 0}, 1e-6);
  }
}

TEST_CASE("imu: the collection window averages the truth; a frame becomes readable exactly at start + window + lag") {
  SUBCASE("lag and window, as for every sensor") {
    test::check_timing_rule(Scene{}, [](BodyId body, SensorTiming timing) {
      return std::make_shared<Imu>("imu", Mount{body, Pose{}}, timing, ImuParams{});
    });
  }
  SUBCASE("a(t) = j t averaged over [start, end] is j (start + end) / 2, for any step") {
    const double j = 3.0;  // m/s^3
    Trajectory t = [j](double s) { return Pose{{j * s * s * s / 6, 0, 0}, Eigen::Quaterniond::Identity()}; };
    for (double dt : {0.01, 0.007, 0.003}) {
      CAPTURE(dt);
      const auto frames = record(t, Pose{}, 1.0, {}, {.rate = 10, .window = 0.05}, dt);
      REQUIRE(frames.size() >= 9);
      for (const auto& f : frames) {
        CAPTURE(f.start);
        check_near(vec3(f, "accel_true"), {j * (f.start + f.end) / 2, 0, kG}, 1e-4);
      }
    }
  }
  SUBCASE("window 0 between steps: interpolated at the frame time") {
    const double j = 3.0;
    Trajectory t = [j](double s) { return Pose{{j * s * s * s / 6, 0, 0}, Eigen::Quaterniond::Identity()}; };
    // Steps of 0.03 s never land on 0.1 s multiples except every 0.3 s;
    // linear interpolation of a linear a(t) is exact.
    const auto frames = record(t, Pose{}, 0.9, {}, {.rate = 10}, 0.03);
    REQUIRE(frames.size() == 10);
    for (const auto& f : frames) check_near(vec3(f, "accel_true"), {j * f.start, 0, kG}, 1e-4);
  }
}

TEST_CASE("imu: white noise has the sigma asked for (within 3%), zero mean, no correlation") {
  ImuParams p;
  p.accel.noise.noise_stddev = Eigen::Vector3d::Constant(0.0075);
  p.gyro.noise.noise_stddev = Eigen::Vector3d::Constant(0.001);
  // 20000 frames per axis: the sample sigma's relative standard error is
  // 1 / sqrt(2 N) = 0.5%, so 3% is 6 standard errors; the mean's is
  // sigma / sqrt(N) = 0.7% of sigma, checked to 5 standard errors.
  const size_t n = 20000;
  auto frames = record(still(), Pose{}, n / 100.0, p);
  REQUIRE(frames.size() >= n);  // the sum of steps may end a hair short of the last frame
  frames.resize(n);
  for (int a = 0; a < 3; ++a) {
    CAPTURE(a);
    const auto ax = axis(frames, "accel", a), gy = axis(frames, "gyro", a);
    const Stats sa = stats(ax), sg = stats(gy);
    CHECK(sa.stddev == doctest::Approx(0.0075).epsilon(0.03));
    CHECK(sg.stddev == doctest::Approx(0.001).epsilon(0.03));
    CHECK(std::abs(sa.mean - (a == 2 ? kG : 0.0)) <= 5 * 0.0075 / std::sqrt(double(n)) + 2e-6);
    CHECK(std::abs(sg.mean) <= 5 * 0.001 / std::sqrt(double(n)));
    // Lag-1 autocorrelation of white noise: standard error 1 / sqrt(N).
    double c = 0;
    for (size_t i = 1; i < n; ++i) c += (ax[i] - sa.mean) * (ax[i - 1] - sa.mean);
    CHECK(std::abs(c / double(n - 1) / (sa.stddev * sa.stddev)) <= 5 / std::sqrt(double(n)));
  }
  // Axes and the two instruments draw independent numbers.
  const auto x = axis(frames, "accel", 0), y = axis(frames, "accel", 1), g = axis(frames, "gyro", 0);
  const Stats sx = stats(x), sy = stats(y), sg = stats(g);
  double cxy = 0, cxg = 0;
  for (size_t i = 0; i < n; ++i) {
    cxy += (x[i] - sx.mean) * (y[i] - sy.mean);
    cxg += (x[i] - sx.mean) * (g[i] - sg.mean);
  }
  CHECK(std::abs(cxy / double(n - 1) / (sx.stddev * sy.stddev)) <= 5 / std::sqrt(double(n)));
  CHECK(std::abs(cxg / double(n - 1) / (sx.stddev * sg.stddev)) <= 5 / std::sqrt(double(n)));
}

TEST_CASE("imu: with drift on, the Allan deviation falls as tau^-1/2 at short tau and rises as tau^+1/2 at long tau") {
  // The report's Figure 6.1 accelerometer: r_a = 0.0075, b_0 = 0.001,
  // t_a = 0.1 s, at 100 Hz (tau0 = 0.01 s). Expected
  //   AVAR(tau) = sigma^2 tau0 / tau + K^2 tau / 3,  K = b_0 / sqrt(t_a)
  // (white noise, then rate random walk; crossover near 0.4 s).
  ImuParams p;
  p.accel.noise.noise_stddev = Eigen::Vector3d::Constant(0.0075);
  p.accel.noise.random_walk_stddev = Eigen::Vector3d::Constant(0.001);
  p.accel.noise.random_walk_time = 0.1;
  const double sigma = 0.0075, tau0 = 0.01, k = 0.001 / std::sqrt(0.1);
  const double seconds = 4000;  // 400001 frames (400000 if the summed steps end short)
  const auto frames = record(still(), Pose{}, seconds, p);
  REQUIRE(frames.size() >= 400000);
  const std::vector<size_t> m = {1, 4, 1000, 4000};  // tau = 0.01, 0.04, 10, 40 s
  std::vector<double> avar(m.size(), 0.0);
  for (int a = 0; a < 3; ++a) {  // mean AVAR of the three axes: three independent estimates
    const auto adev = allan_deviation(axis(frames, "accel", a), m);
    for (size_t i = 0; i < m.size(); ++i) avar[i] += adev[i] * adev[i] / 3;
  }
  std::vector<double> adev(m.size());
  for (size_t i = 0; i < m.size(); ++i) {
    adev[i] = std::sqrt(avar[i]);
    const double tau = m[i] * tau0;
    const double want = std::sqrt(sigma * sigma * tau0 / tau + k * k * tau / 3);
    CAPTURE(tau);
    CAPTURE(adev[i]);
    CAPTURE(want);
    // Short tau: ~1.2e6 clusters, error << 1%; at tau = 40 s only
    // 4000 s / 40 s = 100 clusters per axis (overlapping estimates, 3 axes):
    // ~6% standard error on the deviation, checked to 25%.
    CHECK(adev[i] == doctest::Approx(want).epsilon(m[i] < 100 ? 0.02 : 0.25));
  }
  const double short_slope = std::log(adev[1] / adev[0]) / std::log(4.0);
  const double long_slope = std::log(adev[3] / adev[2]) / std::log(4.0);
  MESSAGE("Allan deviation " << adev[0] << " " << adev[1] << " " << adev[2] << " " << adev[3]
                              << "; slopes " << short_slope << " (short tau), " << long_slope << " (long tau)");
  CHECK(short_slope == doctest::Approx(-0.5).epsilon(0.04));  // +-0.02
  // Each end ~4-6% standard error: the slope's is ~0.05; checked to +-0.15.
  CHECK(long_slope == doctest::Approx(0.5).epsilon(0.3));
}

TEST_CASE("imu: constant bias, scale factor and saturation") {
  ImuParams p;
  p.accel.noise.bias = {0.1, -0.2, 0.0};
  p.accel.scale_error = {0.0, 0.0, 0.01};
  p.gyro.range = 1.0;
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{0, 0, 0}, {0, 0, 3.0}});
  Scene scene;
  SensorManager manager(scene, world, test::devices());
  auto imu = std::make_shared<Imu>("imu", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  manager.add_sensor(imu);
  run(world, manager, 0.5, 0.01);
  for (const auto& f : frames_of(*imu)) {
    check_near(vec3(f, "accel"), {0.1, -0.2, 1.01 * kG}, 1e-5);
    check_near(vec3(f, "gyro"), {0, 0, 1.0}, 1e-7);  // 3 rad/s clamped to the 1 rad/s range
    check_near(vec3(f, "gyro_true"), {0, 0, 3.0}, 1e-6);
  }
}

TEST_CASE("imu: the same seed gives identical frames, whatever sensors come after; another seed differs") {
  ImuParams p;
  p.accel.noise.noise_stddev = Eigen::Vector3d::Constant(0.01);
  p.accel.noise.random_walk_stddev = Eigen::Vector3d::Constant(0.01);
  p.accel.noise.random_walk_time = 1;
  p.gyro.noise.markov_stddev = Eigen::Vector3d::Constant(0.01);
  p.gyro.noise.markov_time = 2;
  auto go = [&](uint64_t seed, bool extra) {
    World world;
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{1, 0, 0}, {0, 0, 0.3}});
    Scene scene;
    SensorManager manager(scene, world, test::devices(), {.seed = seed});
    auto imu = std::make_shared<Imu>("imu", Mount{body, Pose{}}, SensorTiming{.rate = 100}, p);
    manager.add_sensor(imu);
    if (extra) {
      GpsParams g;
      g.noise.noise_stddev = Eigen::Vector3d::Constant(1);
      manager.add_sensor(std::make_shared<Gps>("gps", Mount{body, Pose{}}, SensorTiming{.rate = 10}, g));
      manager.add_sensor(std::make_shared<Imu>("imu2", Mount{body, Pose{}}, SensorTiming{.rate = 100}, p));
    }
    run(world, manager, 1.0, 0.01);
    std::vector<float> v;
    for (const auto& f : frames_of(*imu))
      for (const char* c : {"accel", "gyro"})
        for (float x : f.find(c)->floats()) v.push_back(x);
    return v;
  };
  const auto a = go(5, false), b = go(5, true), c = go(6, false);
  REQUIRE(a.size() == 101 * 6);
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("imu: bad input is a sensorcl::Error") {
  const Mount m{0, Pose{}};
  auto make = [&](ImuParams p, SensorTiming t = {.rate = 100}) { return Imu("imu", m, t, p); };
  ImuParams p;
  CHECK_NOTHROW(make(p));
  p.accel.noise.noise_stddev.x() = -0.1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.gyro.noise.random_walk_stddev.y() = -1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.gyro.noise.random_walk_time = -0.1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.accel.noise.markov_time = -1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.accel.noise.noise_stddev.z() = NAN;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.accel.scale_error.x() = -1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.gyro.range = 0;
  CHECK_THROWS_AS(make(p), Error);
  // Window longer than the period (0.01 s at 100 Hz).
  CHECK_THROWS_AS(make({}, {.rate = 100, .window = 0.02}), Error);
  CHECK_THROWS_AS(make({}, {.rate = 0}), Error);
  CHECK_THROWS_AS(make({}, {.rate = 100, .lag = -1}), Error);
  try {
    p = {};
    p.gyro.noise.noise_stddev.x() = -2;
    make(p);
    FAIL("no throw");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("gyroscope") != std::string::npos);
    CHECK(std::string(e.what()).find("noise_stddev") != std::string::npos);
  }
}

TEST_CASE("imu: the imu_stationary sample writes its CSV, Allan deviations and plots; without gnuplot still exit 0") {
  namespace fs = std::filesystem;
  test::TempDir dir("imu_stationary");
  const std::string bin = std::string(SENSORCL_BIN_DIR) + "/imu_stationary";
  const std::string out = (dir / "out").string();
  REQUIRE(std::system((bin + " --seconds 2 --seed 4 --out '" + out + "' > /dev/null").c_str()) == 0);
  std::ifstream csv(dir / "out/imu.csv");
  std::string line;
  std::getline(csv, line);
  CHECK(line == "t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z");
  size_t rows = 0;
  while (std::getline(csv, line)) {
    CAPTURE(line);
    double v[7];
    REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6]) == 7);
    CHECK(v[0] == doctest::Approx(rows * 0.01));
    CHECK(std::abs(v[3] - kG) <= 0.1);  // +g on z, noise 0.0075 and a drift of ~0.005 over 2 s
    CHECK(std::abs(v[1]) <= 0.1);
    CHECK(std::abs(v[6]) <= 0.01);
    ++rows;
  }
  CHECK(rows == 201);  // k / 100 <= 2 s
  CHECK(fs::exists(dir / "out/allan.csv"));
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    for (const char* png : {"timeseries.png", "allan.png"}) {
      CAPTURE(png);
      REQUIRE(fs::exists(dir / "out" / png));
      std::ifstream in(dir / "out" / png, std::ios::binary);
      char magic[8] = {};
      in.read(magic, 8);
      CHECK(std::string(magic, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
    }
  } else {
    MESSAGE("gnuplot is not installed: the PNGs are not checked");
  }
  // No gnuplot on the PATH: the CSVs, a message, exit 0.
  const std::string bare = (dir / "bare").string();
  const std::string msg = (dir / "msg.txt").string();
  REQUIRE(std::system(("PATH=/nonexistent " + bin + " --seconds 1 --out '" + bare + "' > '" + msg + "'").c_str()) == 0);
  CHECK(fs::exists(dir / "bare/imu.csv"));
  CHECK(!fs::exists(dir / "bare/allan.png"));
  std::ifstream m(msg);
  std::stringstream text;
  text << m.rdbuf();
  CHECK(text.str().find("gnuplot not found") != std::string::npos);
  // Usage errors exit 2.
  for (const char* bad : {" --seconds 0", " --seconds x", " --seed -", " --bogus"}) {
    CAPTURE(bad);
    const int rc = std::system((bin + bad + " > /dev/null 2>&1").c_str());
    CHECK(WIFEXITED(rc));
    CHECK(WEXITSTATUS(rc) == 2);
  }
}
