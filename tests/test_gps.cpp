// The GPS against GeographicLib and analytic answers: the reference point at
// the origin, a geodesic 1 km north, metric noise at 60 deg latitude (noise in
// ENU metres before the conversion), the window midpoint of a moving body,
// the Gauss-Markov bias, window and lag semantics, determinism, bad input.
#include <doctest/doctest.h>

#include <cmath>
#include <numeric>

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "tests/support.hpp"
#include "tests/timing_check.hpp"

using namespace sensorcl;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kA = 6378137.0, kF = 1 / 298.257223563;  // WGS84

void run(World& world, SensorManager& manager, double seconds, double dt) {
  test::run_and_flush(world, manager, seconds, dt);
}
using test::frames_of;

std::vector<Frame> record(const Pose& start, const ConstantVelocity& v, GpsParams params, SensorTiming timing,
                          double seconds, double dt = 0.01, const Pose& mount = {}, uint64_t seed = 1) {
  World world;
  const BodyId body = world.add_kinematic(start, v);
  Scene scene;
  SensorManager manager(scene, world, test::devices(), {.seed = seed});
  auto gps = std::make_shared<Gps>("gps", Mount{body, mount}, timing, params);
  manager.add_sensor(gps);
  run(world, manager, seconds, dt);
  return frames_of(*gps);
}

Pose at(const Eigen::Vector3d& p) { return Pose{p, Eigen::Quaterniond::Identity()}; }

Eigen::Vector3d vec3(const Frame& f, const char* name) {
  const Channel* c = f.find(name);
  REQUIRE(c);
  REQUIRE(c->floats().size() == 3);
  return {c->floats()[0], c->floats()[1], c->floats()[2]};
}

using test::Stats;
using test::stats;

}  // namespace

TEST_CASE("gps: at the origin it reports the reference point exactly") {
  for (const auto& point : {std::tuple{42.283, -71.35, 0.0}, {-33.9, 151.2, 55.0}, {89.9, 10.0, -20.0}}) {
    // Not a structured binding: clang before 16 cannot name one in CAPTURE's lambda.
    const double lat = std::get<0>(point), lon = std::get<1>(point), h = std::get<2>(point);
    GpsParams p;
    p.latitude = lat;
    p.longitude = lon;
    p.altitude = h;
    CAPTURE(lat);
    const auto frames = record(Pose{}, ConstantVelocity{}, p, {.rate = 10}, 0.5);
    REQUIRE(frames.size() == 6);
    for (const auto& f : frames) {
      // float64 channels: only LocalCartesian's round trip (~1e-14 deg) remains.
      CHECK(std::abs(gps_value(f, "latitude") - lat) <= 1e-12);
      CHECK(std::abs(gps_value(f, "longitude") - lon) <= 1e-12);
      CHECK(std::abs(gps_value(f, "altitude") - h) <= 1e-8);
      CHECK(vec3(f, "enu") == Eigen::Vector3d::Zero());
      CHECK(gps_value(f, "time") == doctest::Approx(f.start));
    }
  }
}

TEST_CASE("gps: geodetic values and the fix time are float64 channels, the ENU points float32, each with its unit") {
  GpsParams p;
  const auto frames = record(at({1000.0, -2000.0, 30.0}), ConstantVelocity{}, p, {.rate = 10}, 0.2);
  REQUIRE(!frames.empty());
  const Frame& f = frames.front();
  for (const auto& named : {std::pair{"latitude", "deg"}, {"longitude", "deg"}, {"altitude", "m"}, {"time", "s"}}) {
    const char* name = named.first;  // not a structured binding: clang before 16 cannot CAPTURE one
    const char* unit = named.second;
    CAPTURE(name);
    const Channel& c = f.channel(name);
    CHECK(c.type() == ElementType::Float64);
    CHECK(c.unit == unit);
    CHECK(c.size() == 1);
    CHECK(gps_value(f, name) == c.at<double>(0, 0));
    CHECK_THROWS_AS((void)c.floats(), Error);  // typed: no silent float view of a double
  }
  // The full double survives: converting back to ENU lands on the truth far
  // below a float's resolution of the latitude (~4e-6 deg = 0.4 m here).
  const Gps gps("g", Mount{}, {.rate = 10}, p);
  const Eigen::Vector3d enu =
      gps.to_enu({gps_value(f, "latitude"), gps_value(f, "longitude"), gps_value(f, "altitude")});
  CHECK((enu - Eigen::Vector3d(1000.0, -2000.0, 30.0)).norm() < 1e-6);
  for (const char* name : {"enu", "enu_true"}) {
    CHECK(f.channel(name).type() == ElementType::Float32);
    CHECK(f.channel(name).unit == "m");
  }
  CHECK_THROWS_AS(gps_value(f, "enu"), Error);  // three float32 values, not one float64
  CHECK_THROWS_AS(gps_value(f, "speed"), Error);
}

TEST_CASE("gps: 1 km north, its latitude matches GeographicLib's geodesic within a millimetre") {
  GpsParams p;  // Natick, MA
  for (double lat0 : {42.283, 0.0, 60.0, -75.0}) {
    CAPTURE(lat0);
    p.latitude = lat0;
    // The mount point is 1 km north: body at 999 m, mount 1 m further along
    // body x, which a 90 deg yaw turns north.
    Pose body = at({0, 999, 0});
    body.orientation = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ());
    const auto frames = record(body, ConstantVelocity{}, p, {.rate = 10}, 0.2, 0.01, at({1, 0, 0}));
    REQUIRE(frames.size() == 3);
    double lat2 = 0, lon2 = 0;
    GeographicLib::Geodesic::WGS84().Direct(lat0, p.longitude, 0.0, 1000.0, lat2, lon2);
    // Metres per degree of latitude: the meridional radius of curvature.
    const double e2 = kF * (2 - kF), s = std::sin(lat0 * kPi / 180);
    const double m_per_deg = kA * (1 - e2) / std::pow(1 - e2 * s * s, 1.5) * kPi / 180;
    for (const auto& f : frames) {
      const double lat = gps_value(f, "latitude"), lon = gps_value(f, "longitude");
      CAPTURE(lat);
      CAPTURE(lat2);
      // The local frame is the tangent plane: 1 km along it is 1 km along the
      // surface to ~1e-5 m (R atan(d / R) vs d), the point ~8 cm above it.
      CHECK(std::abs(lat - lat2) * m_per_deg <= 1e-3);
      if (f.sequence == 0) MESSAGE("latitude " << lat0 << ": " << std::abs(lat - lat2) * m_per_deg << " m from the geodesic");
      CHECK(std::abs(lon - p.longitude) <= 1e-11);
      CHECK(gps_value(f, "altitude") == doctest::Approx(1000.0 * 1000.0 / (2 * 6.37e6)).epsilon(0.01));
      CHECK((vec3(f, "enu_true") - Eigen::Vector3d(0, 1000, 0)).norm() <= 1e-4);
    }
  }
}

TEST_CASE("gps: at latitude 60 deg the east noise in metres has the sigma asked for") {
  GpsParams p;
  p.latitude = 60;
  p.longitude = 10;
  p.noise.noise_stddev = {2.0, 0.5, 3.0};  // east, north, up
  // 20000 fixes: sigma's relative standard error 1 / sqrt(2 N) = 0.5%; 3% is
  // 6 standard errors. Means to 5 standard errors.
  const size_t n = 20000;
  auto frames = record(Pose{}, ConstantVelocity{}, p, {.rate = 100}, n / 100.0);
  REQUIRE(frames.size() >= n);  // the sum of steps may end a hair short of the last frame
  frames.resize(n);
  const GeographicLib::LocalCartesian local(p.latitude, p.longitude, p.altitude);
  std::vector<double> east, north, up, dlon;
  for (const auto& f : frames) {
    double e, nn, u;
    local.Forward(gps_value(f, "latitude"), gps_value(f, "longitude"), gps_value(f, "altitude"), e, nn, u);
    east.push_back(e);
    north.push_back(nn);
    up.push_back(u);
    dlon.push_back(gps_value(f, "longitude") - p.longitude);
    // The reported ENU fix is the one converted.
    CHECK((vec3(f, "enu") - Eigen::Vector3d(e, nn, u)).norm() <= 1e-5);
  }
  const Stats se = stats(east), sn = stats(north), su = stats(up), sl = stats(dlon);
  CHECK(se.stddev == doctest::Approx(2.0).epsilon(0.03));
  CHECK(sn.stddev == doctest::Approx(0.5).epsilon(0.03));
  CHECK(su.stddev == doctest::Approx(3.0).epsilon(0.03));
  CHECK(std::abs(se.mean) <= 5 * 2.0 / std::sqrt(double(n)));
  CHECK(std::abs(sn.mean) <= 5 * 0.5 / std::sqrt(double(n)));
  // In degrees the longitude spreads twice as wide as at the equator:
  // sigma / (N cos 60 deg) with N the prime vertical radius.
  const double e2 = kF * (2 - kF), s = std::sin(60 * kPi / 180);
  const double prime_vertical = kA / std::sqrt(1 - e2 * s * s);
  CHECK(sl.stddev == doctest::Approx(2.0 / (prime_vertical * 0.5) * 180 / kPi).epsilon(0.03));
}

TEST_CASE("gps: a body moving at constant v reports the midpoint of its collection window") {
  const Eigen::Vector3d v(3.0, -4.0, 0.5);
  for (double dt : {0.01, 0.007, 0.013}) {
    CAPTURE(dt);
    const auto frames = record(at({10, 20, 1}), ConstantVelocity{v, {0, 0, 0}}, {}, {.rate = 10, .window = 0.07}, 2.0, dt);
    REQUIRE(frames.size() >= 19);
    for (const auto& f : frames) {
      CAPTURE(f.start);
      const double mid = 0.5 * (f.start + f.end);
      CHECK(f.end - f.start == doctest::Approx(0.07));
      const Eigen::Vector3d want = Eigen::Vector3d(10, 20, 1) + v * mid;
      CHECK((vec3(f, "enu_true") - want).norm() <= 1e-5);
      CHECK((vec3(f, "enu") - want).norm() <= 1e-5);
      CHECK(gps_value(f, "time") == doctest::Approx(mid).epsilon(1e-9));
    }
  }
}

TEST_CASE("gps: a frame becomes readable exactly at start + window + lag") {
  test::check_timing_rule(Scene{}, [](BodyId body, SensorTiming timing) {
    return std::make_shared<Gps>("gps", Mount{body, Pose{}}, timing, GpsParams{});
  });
}

TEST_CASE("gps: the first-order Gauss-Markov bias has the stationary sigma and correlation time asked for") {
  GpsParams p;
  p.noise.markov_stddev = {1.5, 1.5, 1.5};
  p.noise.markov_time = 5.0;  // s
  // 2000 s at 10 Hz: 400 correlation times per axis, 3 axes. The variance of
  // an AR(1) sample variance over T / tau = 400 independent-ish spans has a
  // relative standard error ~ sqrt(tau / T) = 5%, sigma 2.5% per axis,
  // ~1.5% over 3 axes: checked to 8%. Correlation at lag tau: e^-1 = 0.368,
  // standard error ~ sqrt(2 tau / T) / ... ~ 0.04: checked to +-0.1.
  const auto frames = record(Pose{}, ConstantVelocity{}, p, {.rate = 10}, 2000.0, 0.1);
  REQUIRE(frames.size() >= 20000);
  double var = 0, cov = 0;
  const size_t lag = 50;  // 5 s
  for (int a = 0; a < 3; ++a) {
    std::vector<double> x;
    for (const auto& f : frames) x.push_back(vec3(f, "enu")[a]);
    const Stats s = stats(x);
    double c = 0;
    for (size_t i = lag; i < x.size(); ++i) c += (x[i] - s.mean) * (x[i - lag] - s.mean);
    var += s.stddev * s.stddev / 3;
    cov += c / double(x.size() - lag) / 3;
  }
  MESSAGE("Gauss-Markov sigma " << std::sqrt(var) << ", correlation at tau " << cov / var);
  CHECK(std::sqrt(var) == doctest::Approx(1.5).epsilon(0.08));
  CHECK(std::abs(cov / var - std::exp(-1.0)) <= 0.1);
}

TEST_CASE("gps: the same seed gives byte-identical fixes; another seed differs") {
  GpsParams p;
  p.noise.noise_stddev = {1, 1, 2};
  p.noise.markov_stddev = {0.5, 0.5, 0.5};
  p.noise.markov_time = 3;
  auto go = [&](uint64_t seed) {
    std::vector<double> v;  // every value of every channel, float32 and float64 alike
    for (const auto& f : record(Pose{}, ConstantVelocity{{5, 0, 0}, {0, 0, 0}}, p, {.rate = 10}, 2.0, 0.01, {}, seed))
      for (const auto& c : f.channels)
        for (size_t i = 0; i < c.size(); ++i) v.push_back(c.value(i));
    return v;
  };
  const auto a = go(3), b = go(3), c = go(4);
  REQUIRE(!a.empty());
  CHECK(a == b);
  CHECK(a != c);
}

TEST_CASE("gps: bad input is a sensorcl::Error") {
  const Mount m{0, Pose{}};
  auto make = [&](GpsParams p, SensorTiming t = {.rate = 10}) { return Gps("gps", m, t, p); };
  GpsParams p;
  CHECK_NOTHROW(make(p));
  for (double lat : {90.5, -91.0, double(NAN)}) {
    CAPTURE(lat);
    p = {};
    p.latitude = lat;
    CHECK_THROWS_AS(make(p), Error);
  }
  p = {};
  p.latitude = 90;  // the pole itself is fine
  CHECK_NOTHROW(make(p));
  p = {};
  p.longitude = 200;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.noise.noise_stddev.y() = -1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.noise.markov_stddev.x() = -1;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.noise.markov_time = -3;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.noise.random_walk_time = -3;
  CHECK_THROWS_AS(make(p), Error);
  p = {};
  p.enu_from_world = Eigen::Matrix3d::Identity() * 2;
  CHECK_THROWS_AS(make(p), Error);
  CHECK_THROWS_AS(make({}, {.rate = 10, .window = 0.2}), Error);  // longer than the 0.1 s period
  try {
    p = {};
    p.latitude = 123;
    make(p);
    FAIL("no throw");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("latitude") != std::string::npos);
  }
}
