// The public header alone is enough to build a scene, cast rays and run a
// sensor on a moving body.
#include <doctest/doctest.h>

#include <sensorcl/sensorcl.hpp>

TEST_CASE("public header: scene, ray caster and sensor manager from <sensorcl/sensorcl.hpp>") {
  using namespace sensorcl;
  DeviceSet devices = DeviceSet::open({.kind = DeviceKind::Any, .indices = {}, .max_devices = 1});
  Scene scene;
  scene.add_instance(scene.add_mesh(make_plane(100, 100), "ground"));
  DeviceScene on_device(devices[0]);
  on_device.sync(scene);
  const auto hits = RayCaster(devices[0]).cast(on_device, {Ray{{1, 2, 10}, 0, {0, 0, -2}, INFINITY}});
  CHECK(hits[0].t == doctest::Approx(5.0f));  // t is in units of the direction's length

  World world;
  Pose start;
  start.position = {0, 0, 3};
  const BodyId drone = world.add_kinematic(start, ConstantVelocity{{0, 0, 1}, {0, 0, 0}});
  Pose down;  // camera looking straight down: sensor x axis to world -z
  down.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY());
  auto cam = std::make_shared<DepthCamera>("down", Mount{drone, down}, SensorTiming{.rate = 10},
                                           DepthCameraParams{9, 9, 0.5, 50});
  SensorManager manager(scene, world, devices);
  manager.add_sensor(cam);
  for (int i = 0; i < 50; ++i) {
    world.step(0.01);
    manager.update();
  }
  int n = 0;
  while (auto f = cam->output().pop()) {
    CHECK(f->find("range")->at(4, 4) == doctest::Approx(3.0 + f->start).epsilon(1e-5));  // rising at 1 m/s
    ++n;
  }
  CHECK(n == 6);
}
