// The public header alone is enough to build a scene and run a sensor on a
// moving body, and it brings no OpenCL header: the device level is
// <sensorcl/opencl.hpp> (tests/test_opencl_header.cpp).
#include <doctest/doctest.h>

#include <sensorcl/sensorcl.hpp>

#if defined(CL_VERSION_1_0) || defined(CL_HPP_TARGET_OPENCL_VERSION) || defined(__OPENCL_CL_H)
#error "<sensorcl/sensorcl.hpp> must not include OpenCL headers"
#endif

static_assert(SENSORCL_VERSION_MAJOR == 0 && SENSORCL_VERSION_MINOR == 2);

TEST_CASE("public header: the library's version is the headers' version") {
  const sensorcl::Version v = sensorcl::version_numbers();
  CHECK(v.major == SENSORCL_VERSION_MAJOR);
  CHECK(v.minor == SENSORCL_VERSION_MINOR);
  CHECK(v.patch == SENSORCL_VERSION_PATCH);
  CHECK(std::string(sensorcl::version()) == SENSORCL_VERSION_STRING);
}

TEST_CASE("public header: scene and sensor manager from <sensorcl/sensorcl.hpp>") {
  using namespace sensorcl;
  DeviceSet devices = DeviceSet::open({.kind = DeviceKind::Any, .indices = {}, .max_devices = 1});
  Scene scene;
  scene.add_instance(scene.add_mesh(make_plane(100, 100), "ground"));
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
