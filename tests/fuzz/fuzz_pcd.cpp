// libFuzzer harness of the point-cloud reader (engine/pointcloud_io read_pcd).
#include <cstddef>
#include <cstdint>

#include "sensorcl/sensors/pointcloud_io.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return sensorcl::fuzz::read_input("cloud.pcd", data, size, [](const auto& path) { (void)sensorcl::read_pcd(path); });
}
