// libFuzzer harness of the texture reader (scene/mesh_io load_texture): PNG
// and JPEG, recognised by their signature (engine/image_io read_rgb8).
#include <cstddef>
#include <cstdint>

#include "sensorcl/scene/mesh_io.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return sensorcl::fuzz::read_input("texture.img", data, size,
                                    [](const auto& path) { (void)sensorcl::load_texture(path); });
}
