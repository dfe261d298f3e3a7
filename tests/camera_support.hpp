#pragma once
// Camera test fixtures: frames rendered through the SensorManager, channels
// by name, poses and placements.
#include <doctest/doctest.h>

#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "tests/support.hpp"

namespace sensorcl::test {

inline Eigen::Affine3f at(float x, float y, float z) { return Eigen::Affine3f(Eigen::Translation3f(x, y, z)); }

inline Mesh coloured(Mesh mesh, const Eigen::Vector3f& albedo) {
  mesh.materials[0].albedo = albedo;
  return mesh;
}

// Frame 0 of `cam` over `scene`, stepping `world` by 10 ms until the frame's
// window has closed; `attached` instances follow their bodies.
inline Frame render_frame(const Scene& scene, World& world, const std::shared_ptr<Camera>& cam,
                          const std::vector<std::pair<InstanceId, BodyId>>& attached = {}, uint64_t seed = 1) {
  SensorManager manager(scene, world, devices(), {.seed = seed});
  for (auto [i, b] : attached) manager.attach_instance(i, b);
  manager.add_sensor(cam);
  const int steps = 1 + static_cast<int>(std::ceil(cam->timing().window / 0.01 - 1e-9));
  for (int i = 0; i < steps; ++i) {
    world.step(0.01);
    manager.update();
  }
  manager.flush();
  auto f = cam->output().pop();
  REQUIRE(f.has_value());
  return *f;
}

// Frame 0 of one camera at a fixed pose.
inline Frame render(const Scene& scene, const CameraParams& p, const Pose& pose = {}) {
  World world;
  const BodyId body = world.add_kinematic(pose, ConstantVelocity{});
  return render_frame(scene, world, std::make_shared<Camera>("cam", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p));
}

inline const Channel& channel(const Frame& f, const char* name) {
  const Channel* c = f.find(name);
  REQUIRE(c != nullptr);
  return *c;
}

// Looking straight down (sensor x -> world -z); image up is world +x.
inline Pose looking_down(double height) {
  Pose p;
  p.position = {0, 0, height};
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  return p;
}

}  // namespace sensorcl::test
