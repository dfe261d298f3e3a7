#pragma once
// Shared test fixtures: one device set per test process (kernels build once),
// and small geometry helpers.
#include <filesystem>
#include <random>
#include <string>
#include <system_error>

#include <unistd.h>

#include "sensorcl/engine/device_set.hpp"

namespace sensorcl::test {

inline DeviceSet& devices() {
  static DeviceSet set = DeviceSet::open();
  return set;
}
inline Device& device() { return devices()[0]; }

// A fresh directory under the system temp dir, removed with everything in it.
struct TempDir {
  std::filesystem::path path;
  explicit TempDir(const std::string& tag = "sensorcl") {
    static int counter = 0;
    path = std::filesystem::temp_directory_path() /
           std::string(tag).append("-").append(std::to_string(::getpid())).append("-").append(std::to_string(counter++));
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path operator/(const std::string& name) const { return path / name; }
};

}  // namespace sensorcl::test
