#pragma once
// Shared sensor-test helpers, and the one definition of the timing rule,
// checked for every kind of sensor:
// frame k (rate 10 Hz, window 0.02 s, lag 0.05 s) becomes readable exactly
// at k / 10 + 0.07 s, never earlier, stamped [k / 10, k / 10 + 0.02].
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <numeric>
#include <vector>

#include "sensorcl/engine/sensor_manager.hpp"
#include "tests/support.hpp"

namespace sensorcl::test {

// Records t = 0, steps the world for `seconds` updating the manager after
// every step, then flushes.
inline void run_and_flush(World& world, SensorManager& manager, double seconds, double dt) {
  manager.update();
  const auto n = static_cast<long long>(std::llround(seconds / dt));
  for (long long i = 0; i < n; ++i) {
    world.step(dt);
    manager.update();
  }
  manager.flush();
}

// Every frame delivered to a sensor's output, in order.
inline std::vector<Frame> frames_of(Sensor& s) {
  std::vector<Frame> out;
  while (auto f = s.output().pop()) out.push_back(std::move(*f));
  return out;
}

// Mean and sample standard deviation.
struct Stats {
  double mean = 0, stddev = 0;
};
inline Stats stats(const std::vector<double>& v) {
  Stats s;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.stddev = std::sqrt(ss / double(v.size() - 1));
  return s;
}

using SensorFactory = std::function<std::shared_ptr<Sensor>(BodyId body, SensorTiming timing)>;

inline Frame check_timing_rule(const Scene& scene, const SensorFactory& make) {
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, devices());
  auto sensor = make(body, SensorTiming{.rate = 10, .lag = 0.05, .window = 0.02});
  manager.add_sensor(sensor);
  for (int i = 1; i <= 100; ++i) {
    world.step(0.01);
    manager.update();
    const double t = world.time();
    uint64_t expected = 0;  // frames k with k / 10 + 0.07 <= t
    while (expected / 10.0 + 0.07 <= t + 1e-9) ++expected;
    CHECK(sensor->output().delivered() == expected);
  }
  const auto f = sensor->output().pop();
  REQUIRE(f);
  CHECK(f->sequence == 0);
  CHECK(f->start == 0.0);
  CHECK(f->end == doctest::Approx(0.02));
  CHECK(f->available == doctest::Approx(0.07));
  return *f;
}

}  // namespace sensorcl::test
