// The scene's atmosphere against analytic answers: lidar extinction in fog
// and rain, the fog's soft returns against their table as visibility falls,
// snow's extinction and its flakes' false returns and shadows against the
// Poisson law of sensors/lidar.hpp,
// Koschmieder's law on camera pixels, and radar rain loss against ITU-R
// P.838-3.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/lidar_types.h"
#include "sensorcl/scene/atmosphere.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/radar.hpp"
#include "tests/camera_support.hpp"
#include "tests/lidar_support.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

constexpr double kDeg = M_PI / 180.0;

Atmosphere fog(double visibility, double rain = 0) {
  Atmosphere a;
  a.fog_visibility = visibility;
  a.rain_rate = rain;
  return a;
}

LidarParams one_sample(uint32_t columns, std::vector<double> elevations_deg) {
  LidarParams p;
  p.columns = columns;
  p.channels = uint32_t(elevations_deg.size());
  p.elevations.clear();
  for (double e : elevations_deg) p.elevations.push_back(e * kDeg);
  p.hfov = 2 * M_PI;
  p.h_divergence = p.v_divergence = 0;
  p.min_range = 0.5;
  p.max_range = 100;
  return p;
}

Frame lidar_frame(Scene& scene, const LidarParams& p, const Atmosphere& atmosphere, double height) {
  scene.set_atmosphere(atmosphere);
  World world;
  Pose pose;
  pose.position = {0, 0, height};
  const BodyId body = world.add_kinematic(pose, ConstantVelocity{});
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  return test::scan(scene, world, lidar, 1)[0];
}

}  // namespace

TEST_CASE("weather: coefficients - fog from its visibility, rain from its rate, ITU-R P.838-3's table") {
  CHECK(fog(100).fog_extinction() == doctest::Approx(std::log(20.0) / 100));
  CHECK(fog(100).fog_backscatter() == doctest::Approx(0.046 / 100));
  CHECK(fog(0, 10).lidar_extinction() == doctest::Approx(0.01 * std::pow(10.0, 0.6)));
  CHECK(fog(0).lidar_extinction() == 0);
  // P.838-3's tabulated horizontal coefficients: 10 GHz k 0.01217, alpha
  // 1.2571; 20 GHz k 0.09164, alpha 1.0568.
  for (auto [f, k, alpha] : {std::tuple{10e9, 0.01217, 1.2571}, std::tuple{20e9, 0.09164, 1.0568}}) {
    CHECK(rain_attenuation_db_per_km(f, 1.0) == doctest::Approx(k).epsilon(2e-3));
    CHECK(std::log10(rain_attenuation_db_per_km(f, 10.0) / rain_attenuation_db_per_km(f, 1.0)) ==
          doctest::Approx(alpha).epsilon(1e-3));
  }
  CHECK(rain_attenuation_db_per_km(77e9, 0) == 0);
  Scene scene;
  CHECK_THROWS_AS(scene.set_atmosphere(fog(-1)), Error);
}

TEST_CASE("weather: lidar intensity in fog and rain follows e^(-2 alpha R)") {
  // A wall 20 m ahead (reflectance 0.8); visibility 300 m keeps the fog's
  // own returns under the noise floor.
  Scene scene;
  Mesh wall = make_box(Eigen::Vector3f(0.5f, 100, 100));
  wall.materials[0].lidar_reflectance = 0.8f;
  scene.add_instance(scene.add_mesh(wall, "wall"), Eigen::Affine3f(Eigen::Translation3f(20.5f, 0, 0)));
  LidarParams p = one_sample(64, {-10, 0, 10});
  p.hfov = 1.0;
  for (const Atmosphere& a : {fog(300), fog(0, 10), fog(300, 4)}) {
    CAPTURE(a.fog_visibility);
    CAPTURE(a.rain_rate);
    const Frame f = lidar_frame(scene, p, a, 0);
    const Channel& range = f.channel("range");
    const Channel& intensity = f.channel("intensity");
    const double alpha = a.lidar_extinction();
    for (uint32_t ch = 0; ch < p.channels; ++ch)
      for (uint32_t c = 0; c < p.columns; ++c) {
        const double r = range.at(c, ch), cosine = 20.0 / r;
        CHECK(r == doctest::Approx(20 / (std::cos(p.elevations[ch]) *
                                         std::cos(0.5 * p.hfov - p.hfov * (c + 0.5) / p.columns)))
                       .epsilon(1e-5));
        CHECK(intensity.at(c, ch) == doctest::Approx(0.8 * cosine * std::exp(-2 * alpha * r)).epsilon(1e-4).scale(0));
      }
  }
}

TEST_CASE("weather: the share of fog returns grows as visibility falls, beam by beam as lidar_fog_table says") {
  // A lidar 2 m above a ground plane (reflectance 0.3): rings meet it 3.9 to
  // 57 m out, and one ring looks at the sky.
  Scene scene;
  Mesh ground = make_plane(1000, 1000);
  ground.materials[0].lidar_reflectance = 0.3f;
  scene.add_instance(scene.add_mesh(ground, "ground"));
  const std::vector<double> elevations = {-30, -16, -8, -4, -2, 5};
  const LidarParams p = one_sample(36, elevations);
  double last_share = -1;
  for (double visibility : {2000.0, 500.0, 150.0, 60.0, 30.0, 15.0}) {
    CAPTURE(visibility);
    const Atmosphere a = fog(visibility);
    const Frame f = lidar_frame(scene, p, a, 2.0);
    const auto table = lidar_fog_table(p, a, 0.05);
    REQUIRE(!table.empty());
    const Channel& range = f.channel("range");
    const Channel& intensity = f.channel("intensity");
    const Channel& instance = f.channel("instance");
    int fog_returns = 0, mismatches = 0;
    for (uint32_t ch = 0; ch < p.channels; ++ch) {
      // The hard return the beam would give, attenuated, and the table's soft return before it.
      const bool sky = elevations[ch] > 0;
      const double r0 = sky ? p.max_range : 2.0 / std::sin(-elevations[ch] * kDeg);
      const double hard = sky ? 0.0 : 0.3 * std::sin(-elevations[ch] * kDeg) * std::exp(-2 * a.lidar_extinction() * r0);
      const LidarFogPeak soft = table[std::min(table.size() - 1, size_t(r0 / 0.05))];
      const bool expect_fog = soft.intensity > hard && soft.intensity >= p.fog_threshold;
      for (uint32_t c = 0; c < p.columns; ++c) {
        const bool is_fog = !std::isnan(range.at(c, ch)) && instance.values<uint32_t>()[ch * p.columns + c] == kNoId;
        fog_returns += is_fog;
        mismatches += is_fog != expect_fog;
        if (is_fog) {
          CHECK(range.at(c, ch) == doctest::Approx(soft.range).epsilon(1e-6));
          CHECK(intensity.at(c, ch) == doctest::Approx(soft.intensity).epsilon(1e-6));
        }
      }
    }
    CHECK(mismatches == 0);
    const double share = double(fog_returns) / (p.columns * p.channels);
    MESSAGE("visibility " << visibility << " m: fog returns " << share * 100 << " % of beams; soft return "
                          << table.back().intensity << " at " << table.back().range << " m");
    CHECK(share >= last_share);
    last_share = share;
  }
  CHECK(last_share > 0.5);  // at 15 m the fog hides all but the nearest ground
}

TEST_CASE("weather: a fogged camera pixel is Koschmieder's blend of its clear colour and the airlight") {
  Scene scene;
  scene.add_instance(scene.add_mesh(test::coloured(make_box({0.5f, 50, 50}), {0.6f, 0.3f, 0.1f}), "wall"),
                     test::at(10.5f, 0, 0));
  CameraParams p;
  p.width = 32, p.height = 24;
  p.lens.hfov = 1.2;
  p.lights.clear();
  p.ambient = {1, 1, 1};
  const Frame clear = test::render(scene, p);
  Atmosphere a = fog(40);
  a.fog_color = {0.7f, 0.75f, 0.8f};
  scene.set_atmosphere(a);
  const Frame fogged = test::render(scene, p);
  const Channel& before = test::channel(clear, "color");
  const Channel& after = test::channel(fogged, "color");
  const Channel& depth = test::channel(fogged, "depth");
  const double alpha = a.fog_extinction();
  for (uint32_t v = 0; v < p.height; ++v)
    for (uint32_t u = 0; u < p.width; ++u) {
      const double transmit = std::exp(-alpha * depth.at(u, v));
      for (uint32_t c = 0; c < 3; ++c)
        CHECK(after.at(u, v, c) ==
              doctest::Approx(before.at(u, v, c) * transmit + a.fog_color[c] * (1 - transmit)).epsilon(1e-5));
    }
  // Looking away from the wall: the sky is the fog's colour.
  Pose back;
  back.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  const Frame away = test::render(scene, p, back);
  const Channel& sky = test::channel(away, "color");
  for (uint32_t c = 0; c < 3; ++c) CHECK(sky.at(5, 5, c) == doctest::Approx(a.fog_color[c]));
}

TEST_CASE("weather: radar SNR in rain falls by twice the P.838-3 attenuation over the range") {
  Scene scene;
  Mesh plate = make_box(Eigen::Vector3f(0.05f, 0.5f, 0.5f));
  const double d = 60;
  scene.add_instance(scene.add_mesh(plate, "plate"), Eigen::Affine3f(Eigen::Translation3f(float(d) + 0.05f, 0, 0)));
  RadarParams p;
  p.hfov = p.azimuth_resolution = 4 * kDeg;
  p.vfov = 4 * kDeg;
  p.reference_range = 1000;
  double snr[2] = {0, 0};
  for (int rain = 0; rain < 2; ++rain) {
    scene.set_atmosphere(fog(0, rain ? 25.0 : 0.0));
    World world;
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
    auto radar = std::make_shared<Radar>("r", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
    SensorManager manager(scene, world, test::devices());
    manager.add_sensor(radar);
    for (int i = 0; i < 2; ++i) {
      world.step(0.005);
      manager.update();
    }
    manager.flush();
    const auto dets = radar_detections(*radar->output().pop());
    REQUIRE(dets.size() == 1);
    snr[rain] = dets[0].snr_db;
  }
  const double expected = 2 * rain_attenuation_db_per_km(p.frequency, 25.0) * d / 1000;
  MESSAGE("25 mm/h at 76.5 GHz: " << rain_attenuation_db_per_km(p.frequency, 25.0) << " dB/km; SNR " << snr[0]
                                  << " -> " << snr[1] << " dB at " << d << " m");
  CHECK(snr[0] - snr[1] == doctest::Approx(expected).epsilon(2e-3));
}

namespace {

Atmosphere snow(double rate) {
  Atmosphere a;
  a.snow_rate = rate;
  return a;
}

// C(R) of sensors/lidar.hpp by Simpson's rule on 20000 intervals, from the
// published distributions written out here (not Atmosphere::particles()).
double expected_particles(const LidarParams& p, double snow_rate, double range) {
  const double flake = std::cbrt(10.0), n0 = 3800 * std::pow(snow_rate, -0.87) / flake;
  const double lambda = 2.55 * std::pow(snow_rate, -0.48) / flake;
  const double alpha = M_PI * n0 / std::pow(lambda, 3) * 1e-6;
  const auto rate = [&](double r) {
    const double overlap = std::clamp((r - 0.9) / 0.1, 0.0, 1.0);
    const double full = 0.8 * overlap * std::exp(-2 * alpha * r);
    if (full < p.fog_threshold) return 0.0;
    const double area = M_PI / 4 * std::pow(p.beam_diameter + p.h_divergence * r, 2);
    const double d_min_mm = 1e3 * std::sqrt(4 * area * p.fog_threshold / (M_PI * full));
    return area * n0 / lambda * std::exp(-lambda * d_min_mm);
  };
  const int n = 20000;
  const double h = range / n;
  double s = rate(0) + rate(range);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * rate(i * h);
  return s * h / 3;
}

}  // namespace

TEST_CASE("weather: snow's extinction is twice its flakes' cross-section; the particle table sums the rate") {
  // Gunn and Marshall at 1 mm/h, flakes 10^(1/3) times the melted diameter.
  const double flake = std::cbrt(10.0), n0 = 3800 / flake, lambda = 2.55 / flake;
  CHECK(snow(1).snow_extinction() == doctest::Approx(2 * n0 * M_PI / 4 * 2 / std::pow(lambda, 3) * 1e-6));
  CHECK(snow(1).lidar_extinction() == doctest::Approx(snow(1).snow_extinction()));
  // Its visibility (3 / alpha) lies in the 0.5 to 2 km that 1 mm/h of snow gives.
  CHECK(3 / snow(1).snow_extinction() > 500);
  CHECK(3 / snow(1).snow_extinction() < 2000);
  CHECK(snow(5).snow_extinction() > snow(1).snow_extinction());
  Atmosphere sleet = snow(1);
  sleet.rain_rate = 1;
  Scene scene;
  CHECK_THROWS_AS(scene.set_atmosphere(sleet), Error);
  CHECK_THROWS_AS(scene.set_atmosphere(snow(-1)), Error);

  LidarParams p = one_sample(8, {0});
  p.h_divergence = p.v_divergence = 3e-3;
  const auto table = lidar_precipitation_table(p, snow(2), 0.05);
  REQUIRE(table.size() == size_t(std::ceil(p.max_range / 0.05)) + 1);
  CHECK(table[0].count == 0);
  for (double r : {2.0, 5.0, 10.0, 40.0}) {
    CAPTURE(r);
    CHECK(table[size_t(std::lround(r / 0.05))].count == doctest::Approx(expected_particles(p, 2, r)).epsilon(2e-3));
  }
  CHECK(lidar_precipitation_table(p, fog(100), 0.05).empty());
  // Rain's drops hardly clear the default threshold: under 1 % of beams see one within 20 m at 10 mm/h.
  CHECK(lidar_precipitation_table(p, fog(0, 10), 0.05)[400].count < 0.01);
}

TEST_CASE("weather: snowflakes give false returns and shadow the wall behind, as often as 1 - e^(-C(R)) says") {
  // A wall 10.5 m ahead, a fan of single-ray beams with 3 mrad divergence in 2 mm/h of snow.
  Scene scene;
  Mesh wall = make_box(Eigen::Vector3f(0.5f, 200, 200));
  wall.materials[0].lidar_reflectance = 0.8f;
  scene.add_instance(scene.add_mesh(wall, "wall"), Eigen::Affine3f(Eigen::Translation3f(11.0f, 0, 0)));
  LidarParams p = one_sample(2000, {-2, -1, 0, 1, 2});
  p.hfov = 0.2;
  p.h_divergence = p.v_divergence = 3e-3;
  const double beams = p.columns * p.channels;
  const double expected = 1 - std::exp(-expected_particles(p, 2, 10.5));
  const double tolerance = 4 * std::sqrt(expected * (1 - expected) / beams);
  CAPTURE(expected);
  REQUIRE(expected > 0.1);

  SUBCASE("first return: every beam that meets a flake reports it, nearer than the wall, without ids") {
    p.return_mode = ReturnMode::First;
    const Frame f = lidar_frame(scene, p, snow(2), 0);
    const Channel& range = f.channel("range");
    const Channel& instance = f.channel("instance");
    int flakes = 0;
    for (uint32_t i = 0; i < p.columns * p.channels; ++i) {
      const float r = range.floats()[i];
      REQUIRE(!std::isnan(r));
      if (instance.values<uint32_t>()[i] != kNoId) continue;
      ++flakes;
      CHECK(r > 0.9f);
      CHECK(r < 10.51f);
    }
    CHECK(flakes / beams == doctest::Approx(expected).epsilon(tolerance / expected));
    MESSAGE("2 mm/h of snow, wall at 10.5 m: flake returns on " << 100 * flakes / beams << " % of beams, expected "
                                                                << 100 * expected << " %");
  }
  SUBCASE("last return: the wall, its echo kept at 1 - f behind a flake; a threshold drops some") {
    p.return_mode = ReturnMode::Last;
    const double clear_share_floor = std::exp(-2 * snow(2).lidar_extinction() * 10.6) * 0.8;
    for (double threshold : {0.0, 0.5}) {
      CAPTURE(threshold);
      p.intensity_threshold = threshold;
      const Frame f = lidar_frame(scene, p, snow(2), 0);
      const Channel& range = f.channel("range");
      const Channel& intensity = f.channel("intensity");
      const Channel& instance = f.channel("instance");
      int shadowed = 0, dropped = 0;
      for (uint32_t c = 0; c < p.columns; ++c)
        for (uint32_t ch = 0; ch < p.channels; ++ch) {
          const size_t i = size_t(ch) * p.columns + c;
          if (std::isnan(range.floats()[i])) {
            ++dropped;
            continue;
          }
          CHECK(instance.values<uint32_t>()[i] != kNoId);
          const double r = range.floats()[i], cosine = 10.5 / r;
          const double clear = 0.8 * cosine * std::exp(-2 * snow(2).lidar_extinction() * r);
          CHECK(intensity.floats()[i] <= clear * (1 + 1e-5));
          shadowed += intensity.floats()[i] < clear * (1 - 1e-4);
        }
      if (threshold == 0) {
        CHECK(dropped == 0);
        CHECK(shadowed / beams == doctest::Approx(expected).epsilon(tolerance / expected));
      } else {
        // A flake filling more than about 40 % of the beam drops the wall.
        CHECK(clear_share_floor > threshold);
        CHECK(dropped > 0);
        CHECK(dropped / beams < expected);
        MESSAGE("last return, threshold 0.5: " << 100 * dropped / beams << " % of beams drop out");
      }
    }
  }
  SUBCASE("the same seed gives the same flakes, byte for byte") {
    p.return_mode = ReturnMode::First;
    const Frame a = lidar_frame(scene, p, snow(2), 0), b = lidar_frame(scene, p, snow(2), 0);
    const auto ra = a.channel("range").floats(), rb = b.channel("range").floats();
    REQUIRE(ra.size() == rb.size());
    CHECK(std::memcmp(ra.data(), rb.data(), ra.size_bytes()) == 0);
  }
}
