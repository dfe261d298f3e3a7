// libFuzzer harness of the PLY point reader (sensors/pointcloud_io read_ply_points).
#include <cstddef>
#include <cstdint>

#include "sensorcl/sensors/pointcloud_io.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return sensorcl::fuzz::read_input("cloud.ply", data, size,
                                    [](const auto& path) { (void)sensorcl::read_ply_points(path); });
}
