// libFuzzer harness of one mesh reader (load_mesh), chosen at build time by
// SENSORCL_FUZZ_EXTENSION (".ply", ".stl", ".off"); ".obj" also fuzzes the
// MTL reader: the bytes after a line "#---mtl" become the file m.mtl beside
// m.obj (the seed corpus's OBJs say "mtllib m.mtl").
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "sensorcl/scene/mesh_io.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sensorcl;
  std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const std::string extension = SENSORCL_FUZZ_EXTENSION;
  if (extension == ".obj") {
    constexpr std::string_view kSplit = "\n#---mtl\n";
    const size_t at = bytes.find(kSplit);
    fuzz::write_input("m.mtl", at == std::string_view::npos ? std::string_view() : bytes.substr(at + kSplit.size()));
    if (at != std::string_view::npos) size = at;
  }
  return fuzz::read_input("m" + extension, data, size, [](const auto& path) { (void)load_mesh(path); });
}
