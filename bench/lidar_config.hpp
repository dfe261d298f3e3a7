#pragma once
// The lidar every lidar study renders: HDL-32E-like elevations
// -30.67..+10.67 deg but `channels` uniform channels, 360 deg, 1-100 m,
// 3 mrad divergence, rectangular beam of (2r - 1)^2 samples, strongest
// return, no noise. Only columns, channels and the sample radius vary.
#include <cmath>
#include <cstdint>

#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/sensors/lidar.hpp"

namespace sensorcl::bench {

inline LidarParams study_lidar(uint32_t columns, uint32_t channels, uint32_t sample_radius) {
  constexpr double kDeg = M_PI / 180.0;
  LidarParams p;
  p.columns = columns;
  p.channels = channels;
  p.hfov = 2 * M_PI;
  p.vfov_min = -30.67 * kDeg;
  p.vfov_max = 10.67 * kDeg;
  p.elevations.clear();
  p.min_range = 1.0;
  p.max_range = 100.0;
  p.sample_radius = sample_radius;
  p.h_divergence = p.v_divergence = 3e-3;
  p.return_mode = ReturnMode::Strongest;
  p.noise = {};
  return p;
}

// The report's lidar rate for Figures 4.6 and 4.7 (within the HDL-32E's range).
constexpr double kStudyLidarRate = 5.0;

// Simulated seconds a lidar study times (10 by default, 0.4 under --quick);
// fewer than one frame would time nothing: Error.
inline double study_lidar_seconds(const StudyOptions& opt) {
  const double sim = opt.sim(10.0, 0.4);
  if (sim < 1.0 / kStudyLidarRate - 1e-9)
    throw Error("--sim-seconds " + cell(sim) + " is shorter than one 5 Hz lidar frame (0.2 s): nothing to time", "");
  return sim;
}

}  // namespace sensorcl::bench
