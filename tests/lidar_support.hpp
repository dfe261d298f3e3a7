#pragma once
// Shared lidar test fixture: run a lidar over a scene for whole frames.
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "tests/support.hpp"

namespace sensorcl::test {

// Runs one or more frames of `lidar` over `scene`, the lidar on `body`.
inline std::vector<Frame> scan(const Scene& scene, World& world, std::shared_ptr<Lidar> lidar, int frames,
                        const std::vector<std::pair<InstanceId, BodyId>>& attached = {}, uint64_t seed = 1) {
  SensorManager manager(scene, world, test::devices(), {.seed = seed});
  for (auto [i, b] : attached) manager.attach_instance(i, b);
  manager.add_sensor(lidar);
  const double period = 1.0 / lidar->timing().rate;
  const int steps = static_cast<int>(std::round((frames - 1) * period / 0.01)) + 1 +
                    static_cast<int>(std::ceil(lidar->timing().window / 0.01));
  for (int i = 0; i < steps; ++i) {
    world.step(0.01);
    manager.update();
  }
  manager.flush();
  std::vector<Frame> out;
  while (auto f = lidar->output().pop()) out.push_back(*f);
  return out;
}

}  // namespace sensorcl::test
