// libFuzzer harness of the OpenEXR reader (engine/image_io read_exr).
#include <cstddef>
#include <cstdint>

#include "sensorcl/engine/base/image_io.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return sensorcl::fuzz::read_input("image.exr", data, size, [](const auto& path) { (void)sensorcl::read_exr(path); });
}
