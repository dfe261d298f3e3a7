// Every embedded kernel program builds with -Werror on every device, at the
// device's packet width and at width 1 (the GPU form), and the packet width
// follows the device (choose_packet_width) unless overridden.
#include <doctest/doctest.h>

#include <cstdlib>
#include <regex>
#include <string>

#include "sensorcl/engine/opencl.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/kernel_sources.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

// The first kernel a program defines (the build is per program, so one
// kernel object is enough to force it).
std::string first_kernel(const std::string& source) {
  static const std::regex pattern(R"(kernel\s+void\s+(\w+)\s*\()");
  std::smatch m;
  REQUIRE(std::regex_search(source, m, pattern));
  return m[1];
}

}  // namespace

TEST_CASE("kernels: every program builds warning-free (-Werror) on every device") {
  size_t programs = 0;
  for (const std::string& name : kernel_source_names()) {
    if (!name.ends_with(".cl")) continue;
    ++programs;
    const std::string kernel = first_kernel(kernel_source(name));
    for (auto& dev : test::devices()) {
      for (int width : {dev->packet_width(), 1}) {
        CAPTURE(name);
        CAPTURE(width);
        CAPTURE(dev->label());
        try {
          dev->kernel(name, kernel, "-DSCL_PACKET=" + std::to_string(width) + " -Werror");
        } catch (const Error& e) {
          FAIL_CHECK(std::string(e.what()));  // the build log, not a pointer
        }
      }
    }
  }
  CHECK(programs >= 9);

  // The check can fail: a source with a default-on warning (an assignment
  // as a condition) builds, but not with -Werror.
  const std::string noisy = "kernel void noisy(global int* out) { int x = out[0]; if (x = 2) out[1] = x; }";
  Device& dev = test::device();
  CHECK_NOTHROW(dev.kernel_from_source("noisy.cl", noisy, "noisy"));
  CHECK_THROWS_WITH_AS(dev.kernel_from_source("noisy.cl", noisy, "noisy", "-Werror"), doctest::Contains("assignment as a condition"), Error);
}

TEST_CASE("kernels: the packet width follows the device's native float width") {
  DeviceInfo cpu;
  cpu.kind = DeviceKind::Cpu;
  cpu.native_float_width = 8;  // AVX2
  CHECK(choose_packet_width(cpu) == 8);
  cpu.native_float_width = 16;  // AVX-512
  CHECK(choose_packet_width(cpu) == 16);
  cpu.native_float_width = 4;  // SSE, NEON
  CHECK(choose_packet_width(cpu) == 4);
  cpu.native_float_width = 1;
  CHECK(choose_packet_width(cpu) == 4);
  DeviceInfo gpu;
  gpu.kind = DeviceKind::Gpu;
  gpu.native_float_width = 1;
  CHECK(choose_packet_width(gpu) == 1);

  // Opened devices: their own width, or the override.
  for (auto& dev : test::devices()) {
    const char* env = std::getenv("SENSORCL_PACKET_WIDTH");
    CHECK(dev->packet_width() == (env ? std::atoi(env) : choose_packet_width(dev->info())));
  }
  DeviceSelector forced;
  forced.max_devices = 1;
  forced.packet_width = 4;
  CHECK(DeviceSet::open(forced)[0].packet_width() == 4);
  forced.packet_width = 3;
  CHECK_THROWS_AS(DeviceSet::open(forced), Error);
}

TEST_CASE("kernels: the lidar reduction builds warning-free in its specialisations") {
  // sensors/lidar.cpp builds lidar_reduce per lidar with its samples per
  // beam and return mode as constants: every mode, at 1 and at 121 samples.
  for (int mode = 0; mode <= 4; ++mode)
    for (int samples : {1, 121}) {
      CAPTURE(samples);
      CAPTURE(mode);
      try {
        test::device().kernel("lidar_reduce.cl", "lidar_reduce",
                              "-DSCL_LIDAR_BEAM_SAMPLES=" + std::to_string(samples) +
                                  " -DSCL_LIDAR_RETURN_MODE=" + std::to_string(mode) + " -Werror");
      } catch (const Error& e) {
        FAIL_CHECK(std::string(e.what()));
      }
    }
}

TEST_CASE("kernels: the camera builds warning-free with its supersampling factor as a constant") {
  // sensors/camera.cpp builds camera.cl per factor (-DSCL_CAMERA_SUPERSAMPLE):
  // the smallest, an even and the largest (camera_types.h's limit).
  for (int s : {1, 2, int(kCameraMaxSupersample)}) {
    CAPTURE(s);
    const std::string options = "-DSCL_PACKET=" + std::to_string(test::device().packet_width()) +
                                " -DSCL_CAMERA_SUPERSAMPLE=" + std::to_string(s) + " -Werror";
    for (const char* kernel : {"camera", "camera_lens_table"}) {
      try {
        test::device().kernel("camera.cl", kernel, options);
      } catch (const Error& e) {
        FAIL_CHECK(std::string(e.what()));
      }
    }
  }
}
