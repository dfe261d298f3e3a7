// libFuzzer harness of the importer's byte form as import_asset reads it
// (scene/asset_wire.hpp decode: the bytes of a child process that may have been
// corrupted by the Assimp crash it isolates), then the import options' steps on the result.
// Seeds: sensorcl-import's output for assimp-testmodels (scripts/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/scene/asset_wire.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace sensorcl;
  try {
    const asset_io::FileAsset asset = asset_io::decode(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz");
    (void)asset_io::encode(asset);
  } catch (const Error&) {
  }
  return 0;
}
