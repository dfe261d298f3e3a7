#pragma once
// The benchmark runner's study interface: one study per file, registered in
// the single table of bench/main.cpp.
#include <filesystem>
#include <string>

#include "engine/device_set.hpp"

namespace sensorcl::bench {

struct StudyOptions {
  std::filesystem::path out = "out/bench";
  bool quick = false;
  uint64_t seed = 1;
  std::string device_kind = "any";
};

// The one device a single-device study runs on (--device-kind).
DeviceSet open_one_device(const StudyOptions& opt);

struct Study {
  const char* name;
  const char* summary;
  int (*run)(const StudyOptions&);
};

int run_raycast(const StudyOptions&);
int run_engine(const StudyOptions&);
int run_lockstep(const StudyOptions&);
int run_lidar(const StudyOptions&);

}  // namespace sensorcl::bench
