// <sensorcl/opencl.hpp> adds the device level to the public header: scene
// copies on a device and the ray caster.
#include <doctest/doctest.h>

#include <sensorcl/opencl.hpp>

TEST_CASE("opencl header: a scene copy on a device and the ray caster") {
  using namespace sensorcl;
  DeviceSet devices = DeviceSet::open({.kind = DeviceKind::Any, .indices = {}, .max_devices = 1});
  Scene scene;
  scene.add_instance(scene.add_mesh(make_plane(100, 100), "ground"));
  DeviceScene on_device(devices[0]);
  on_device.sync(scene);
  const auto hits = RayCaster(devices[0]).cast(on_device, {Ray{{1, 2, 10}, 0, {0, 0, -2}, INFINITY}});
  CHECK(hits[0].t == doctest::Approx(5.0f));  // t is in units of the direction's length

}
