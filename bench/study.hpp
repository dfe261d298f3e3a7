#pragma once
// The benchmark runner's study interface: one study per file, registered in
// the single table of bench/main.cpp. Every study writes <study>.csv,
// <study>.png and <study>.md under --out (bench/report.hpp).
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>

#include "sensorcl/engine/device_set.hpp"

namespace sensorcl::bench {

struct StudyOptions {
  std::filesystem::path out = "out/bench";
  bool quick = false;
  uint64_t seed = 1;
  std::string device_kind = "any";
  double sim_seconds = 0;  // > 0: simulated seconds per configuration (else the study's default)
  uint64_t max_count = 0;  // > 0: cap on sensor counts
  uint64_t max_pixels = 0; // > 0: cap on pixels per camera image (samples included)

  // Simulated seconds to run: --sim-seconds, else `quick_default` under
  // --quick, else the report's `full_default`.
  double sim(double full_default, double quick_default) const {
    return sim_seconds > 0 ? sim_seconds : quick ? quick_default : full_default;
  }
  bool count_allowed(uint64_t count) const { return max_count == 0 || count <= max_count; }
  bool pixels_allowed(uint64_t pixels) const { return max_pixels == 0 || pixels <= max_pixels; }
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
int run_devices(const StudyOptions&);
int run_rig(const StudyOptions&);
int run_lidar_rays(const StudyOptions&);
int run_lidar_count(const StudyOptions&);
int run_camera_noise(const StudyOptions&);
int run_camera_size(const StudyOptions&);
int run_camera_chain(const StudyOptions&);
int run_camera_supersample(const StudyOptions&);
int run_camera_count(const StudyOptions&);
int run_radar(const StudyOptions&);
int run_weather(const StudyOptions&);
int run_ranks(const StudyOptions&);
int run_camera_budget(const StudyOptions&);

}  // namespace sensorcl::bench
