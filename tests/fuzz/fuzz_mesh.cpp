// libFuzzer harness of one mesh or model reader through import_asset (load_mesh for OBJ,
// PLY, STL and OFF; Assimp and scene/asset_assimp.cpp for glTF, GLB, COLLADA, FBX and 3DS),
// chosen at build time by SENSORCL_FUZZ_EXTENSION (".ply", ".gltf", ...); ".obj" also
// fuzzes the MTL reader: the bytes after a line "#---mtl" become the file m.mtl beside
// m.obj (the seed corpus's OBJs say "mtllib m.mtl"). Import options that recentre and
// flip are set, so that the asset layer runs all of its steps.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "sensorcl/scene/asset.hpp"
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
  return fuzz::read_input("m" + extension, data, size, [](const auto& path) {
    ImportOptions options;
    options.flip_winding = true;
    options.recentre = ImportOptions::Recentre::base;
    options.class_ids = {{"a", 1}};
    options.timeout_s = 5;  // within libFuzzer's 10 s per input: a stuck Assimp parser is an Error
    (void)import_asset(path, options).flatten();
  });
}
