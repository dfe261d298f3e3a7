// Device enumeration and selection, and several PoCL devices at once.
#include <doctest/doctest.h>

#include <memory>
#include <string>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

// A sensor whose generate() asks OpenCL for a zero-byte buffer, which every
// implementation refuses with CL_INVALID_BUFFER_SIZE.
class ZeroBufferSensor : public RayTracedSensor {
public:
  using RayTracedSensor::RayTracedSensor;
  uint64_t rays_per_frame() const override { return 1; }
  void generate(DeviceFrame& out, const RenderContext& ctx) override {
    out.channels.push_back({"x", 1, 1, 1, cl::Buffer(ctx.device->context(), CL_MEM_READ_WRITE, 0)});
  }
};

}  // namespace

TEST_CASE("devices: enumeration finds the CPU device and selection honours kind and index") {
  const auto all = DeviceSet::enumerate();
  REQUIRE(!all.empty());
  bool has_cpu = false;
  for (const auto& d : all) has_cpu |= d.kind == DeviceKind::Cpu;
  CHECK(has_cpu);
  DeviceSelector cpu;
  cpu.kind = DeviceKind::Cpu;
  cpu.indices = {0};
  DeviceSet set = DeviceSet::open(cpu);
  REQUIRE(set.size() == 1);
  CHECK(set[0].info().kind == DeviceKind::Cpu);
  CHECK(set[0].packet_width() > 1);  // explicit packets on CPUs (test_kernel_builds: which width)
  CHECK(set[0].label().find("device 0") == 0);
}

TEST_CASE("devices: impossible selections throw sensorcl::Error saying what was seen") {
  DeviceSelector accel;
  accel.kind = DeviceKind::Accelerator;
  try {
    DeviceSet::open(accel);
    FAIL("an accelerator was not expected here");
  } catch (const Error& e) {
    const std::string msg = e.what();
    CHECK(msg.find("Platforms seen") != std::string::npos);
    CHECK(msg.find("pocl-opencl-icd") != std::string::npos);
  }
  DeviceSelector too_far;
  too_far.indices = {99};
  CHECK_THROWS_AS(DeviceSet::open(too_far), Error);
  CHECK_THROWS_AS(parse_device_kind("fpga"), Error);
  CHECK(parse_device_kind("gpu") == DeviceKind::Gpu);
}

TEST_CASE("devices: OpenCL error codes are translated to their names") {
  CHECK(opencl_error_name(-61) == "CL_INVALID_BUFFER_SIZE");
  CHECK(opencl_error_name(0) == "CL_SUCCESS");
  CHECK(opencl_error_name(-5) == "CL_OUT_OF_RESOURCES");
  CHECK(opencl_error_name(-1001) == "CL_PLATFORM_NOT_FOUND_KHR");
  CHECK(opencl_error_name(-9999) == "unknown OpenCL error -9999");
  // Every code of OpenCL 1.2 has a name.
  for (cl_int code = 0; code >= -68; --code) {
    CAPTURE(code);
    if (code < -19 && code > -30) continue;  // no codes there
    CHECK(opencl_error_name(code).rfind("CL_", 0) == 0);
  }
  CHECK(describe(cl::Error(-61, "clCreateBuffer")) == "clCreateBuffer failed: CL_INVALID_BUFFER_SIZE (-61)");
}

TEST_CASE("devices: an OpenCL failure in a frame names the sensor, the call and the error") {
  Scene scene;
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(std::make_shared<ZeroBufferSensor>("zero", Mount{body, Pose{}}, SensorTiming{.rate = 10}));
  std::string message;
  try {
    world.step(0.01);
    manager.update();
    manager.flush();
  } catch (const Error& e) {
    message = e.what();
  }
  CAPTURE(message);
  CHECK(message.find("sensor 'zero'") != std::string::npos);
  CHECK(message.find("clCreateBuffer") != std::string::npos);
  CHECK(message.find("CL_INVALID_BUFFER_SIZE (-61)") != std::string::npos);
}

TEST_SUITE("multi-device") {
  TEST_CASE("devices: POCL_DEVICES gives independent devices, each with its own context and queue") {
    DeviceSet& set = test::devices();
    REQUIRE(set.size() >= 3);  // ctest sets POCL_DEVICES to four pthread devices
    for (size_t i = 0; i < set.size(); ++i) {
      CHECK(set[i].index() == static_cast<int>(i));
      CHECK(set[i].info().compute_units == 1);  // POCL_MAX_PTHREAD_COUNT=1
      for (size_t j = 0; j < i; ++j) CHECK(set[i].context()() != set[j].context()());
    }
    DeviceSelector two;
    two.max_devices = 2;
    CHECK(DeviceSet::open(two).size() == 2);
  }
}
