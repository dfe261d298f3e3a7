#pragma once
// Shared by the libFuzzer harnesses: the readers take paths, so each input is
// written to a file in a per-process directory on tmpfs (/dev/shm when it
// exists) and read back through the library's public entry point. Only
// sensorcl::Error is an expected outcome; any other exception escapes the
// harness and libFuzzer reports it as a crash.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl::fuzz {

inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const std::filesystem::path base = std::filesystem::exists("/dev/shm") ? "/dev/shm" : "/tmp";
    auto d = base / ("sensorcl-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path write_input(const std::string& name, std::string_view bytes) {
  const auto path = scratch_dir() / name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

// Runs `read` on the input written as `name`; a sensorcl::Error is a clean
// rejection of bad input.
template <class Read>
int read_input(const std::string& name, const uint8_t* data, size_t size, Read read) {
  const auto path = write_input(name, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    read(path);
  } catch (const sensorcl::Error&) {
  }
  return 0;
}

}  // namespace sensorcl::fuzz
