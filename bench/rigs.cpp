#include "bench/rigs.hpp"

namespace sensorcl::bench {

CameraParams sunlit_camera(uint32_t width, uint32_t height) {
  CameraParams p;
  p.width = width;
  p.height = height;
  p.lens = {.model = LensModel::FovLens, .hfov = 1.408};
  p.lights.push_back(Light::directional({0.4, 0.25, -0.88}, {2.5, 2.4, 2.2}));  // sun, ~28 deg from zenith
  p.ambient = {0.35, 0.38, 0.45};
  p.sky = {0.5, 0.7, 1.0};
  p.max_range = 1000.0;
  return p;
}

SensorTiming rig_timing(double rate, double window) { return {.rate = rate, .lag = kRigLag, .window = window}; }

std::map<std::string, KernelStat> kernel_stats(DeviceSet& devices) {
  std::map<std::string, KernelStat> sum;
  for (auto& d : devices)
    for (const auto& [name, s] : d->stats()) {
      sum[name].launches += s.launches;
      sum[name].seconds += s.seconds;
    }
  return sum;
}

std::vector<double> kernel_seconds_per_device(DeviceSet& devices) {
  std::vector<double> out;
  for (auto& d : devices) {
    double s = 0;
    for (const auto& [name, k] : d->stats()) s += k.seconds;
    out.push_back(s);
  }
  return out;
}

std::map<std::string, KernelStat> stats_delta(const std::map<std::string, KernelStat>& after,
                                              const std::map<std::string, KernelStat>& before) {
  std::map<std::string, KernelStat> d;
  for (const auto& [name, a] : after) {
    const auto it = before.find(name);
    KernelStat k = a;
    if (it != before.end()) k.launches -= it->second.launches, k.seconds -= it->second.seconds;
    if (k.launches > 0 || k.seconds > 0) d[name] = k;
  }
  return d;
}

}  // namespace sensorcl::bench
