#pragma once
// Internal to the model readers; not installed. The byte form in which the importer process
// (scene/importer/main.cpp) hands a FileAsset to import_asset (scene/asset_assimp.cpp).
//
// Assimp runs in that separate process because its parsers are not safe on malformed input
// (fuzzing Debian's Assimp 5.2 finds heap overflows in the glTF reader and multi-gigabyte
// allocations in the COLLADA, GLB and 3DS readers): a crash there must become an Error
// here, not take the simulation down. So decode() trusts nothing: every count is checked
// against the bytes left before anything is allocated, and the result is validated as a
// reader's would be.
#include <string>
#include <string_view>

#include "sensorcl/scene/asset_detail.hpp"

namespace sensorcl::asset_io {

std::string encode(const FileAsset& asset);
// Throws sensorcl::Error(where) for bytes that are not a well-formed, valid FileAsset.
FileAsset decode(std::string_view bytes, const std::string& where);

}  // namespace sensorcl::asset_io
