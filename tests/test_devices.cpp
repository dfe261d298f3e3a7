// Device enumeration and selection, and several PoCL devices at once.
#include <doctest/doctest.h>

#include "engine/device_set.hpp"
#include "engine/error.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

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
