#pragma once
// Pieces the vehicle-rig studies (`devices`, `rig`) share: the reference
// scene's lighting for shaded cameras, sensor timings, and per-kernel device
// times summed from Device::stats().
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/sensors/camera.hpp"

namespace sensorcl::bench {

// A shaded camera of w x h pixels under a sun: FOV lens (hfov 1.408 rad,
// 80.7 deg), one directional light (shadow rays on), ambient and sky.
// Every pixel casts 2 rays (primary + shadow).
CameraParams sunlit_camera(uint32_t width, uint32_t height);

// Timing of a ray-traced sensor in the rigs: `rate`, collection window
// `window`, frames available kRigLag after the window closes (so the manager
// can render while the dynamics steps on).
constexpr double kRigLag = 0.1;
SensorTiming rig_timing(double rate, double window = 0.0);

// Per-kernel device time (Device::stats()) summed over `devices`.
std::map<std::string, KernelStat> kernel_stats(DeviceSet& devices);
// Device time of all kernels, per device.
std::vector<double> kernel_seconds_per_device(DeviceSet& devices);
// after - before, per kernel name.
std::map<std::string, KernelStat> stats_delta(const std::map<std::string, KernelStat>& after,
                                              const std::map<std::string, KernelStat>& before);

}  // namespace sensorcl::bench
