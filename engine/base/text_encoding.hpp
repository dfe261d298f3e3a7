#pragma once
// Every text reader (OBJ, MTL, OFF, ASCII PLY headers and STL, PCD headers,
// ray files) reads bytes as ASCII/UTF-8. A file saved as UTF-16 or UTF-32
// would otherwise fail later with a misleading reason ("mesh has no faces"),
// so each reader first calls check_text_encoding on the start of its text.
#include <string>
#include <string_view>

namespace sensorcl {

// The encoding `head` (the first bytes of a text) looks like when it is not
// ASCII/UTF-8: "UTF-16LE", "UTF-16BE", "UTF-32LE", "UTF-32BE" (by byte order
// mark, or by the NUL bytes every second or fourth byte that ASCII text
// takes in them), "binary" for other NUL bytes; empty for plain text.
std::string detect_wide_encoding(std::string_view head);

// Throws sensorcl::Error at `where` saying the file is UTF-16 (or UTF-32 or
// binary) and must be saved as ASCII or UTF-8. Looks at the first 64 bytes
// of `head`: pass only the part of a file that must be text.
void check_text_encoding(std::string_view head, const std::string& where);

}  // namespace sensorcl
