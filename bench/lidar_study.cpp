// Study `lidar`: rendering cost of the spinning lidar (sensors/lidar.cpp) on
// the reference scene, 2 m above the ground at the centre. HDL-32E-like
// elevations -30.67..+10.67 deg but 48 uniform channels, 360 deg, 3 mrad
// divergence, strongest return, no noise.
//  - rays/s of a 3800x48 lidar at 1, 9 and 25 samples per beam (r = 1, 2, 3);
//  - the report's comparison (Figure 4.6): 3800x48 beams x 9 samples against
//    11400x144 beams x 1 sample, the same total rays;
//  - the cost of the reduction ("lidar reduce") against the sample tracing
//    ("lidar samples"), per-kernel device time from Device::stats().
// What is timed: Lidar::generate (both kernels and the frame's output
// buffers) followed by a queue finish, called directly with the
// RenderContext the manager would pass. Read-back and host-side frame
// delivery are the manager's, not the frame's rendering, and are left out.
// Configurations are interleaved round by round; the best round of each is
// kept. Writes lidar.csv/.png/.md through StudyReport.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "bench/lidar_config.hpp"
#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/device_scene.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/kernel_sources.hpp"
#include "sensorcl/engine/noise_stream.hpp"
#include "sensorcl/engine/raycaster.hpp"
#include "sensorcl/kernels/lidar_types.h"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/lidar.hpp"

namespace sensorcl::bench {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

constexpr const char* kSamplesKernel = "lidar samples";
constexpr const char* kReduceKernel = "lidar reduce";

struct Config {
  std::string name;
  uint32_t columns, channels, radius;
};

struct Result {
  Config config;
  std::shared_ptr<Lidar> lidar;
  uint64_t rays = 0;  // per frame
  int frames = 0;     // per round
  double wall = 1e30, samples_s = 0, reduce_s = 0;  // best round
  double min_samples_s = 1e30, min_reduce_s = 1e30;  // per frame, best over rounds
  double rays_per_s() const { return double(rays) * frames / wall; }
  double reduce_share() const { return reduce_s / (samples_s + reduce_s); }
};

LidarParams lidar_params(const Config& c) { return study_lidar(c.columns, c.channels, c.radius); }

KernelStat stat_of(const std::map<std::string, KernelStat>& s, const char* name) {
  auto it = s.find(name);
  return it == s.end() ? KernelStat{} : it->second;
}

std::string fmt(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}


}  // namespace

int run_lidar(const StudyOptions& opt) {
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  Pose pose;
  pose.position = Eigen::Vector3d(0.0, 0.0, double(info.ground_height(0.0f, 0.0f)) + 2.0);

  DeviceSet devices = open_one_device(opt);
  Device& dev = devices[0];
  DeviceScene ds(dev);
  ds.sync(scene);

  // --quick: a third of the columns (same ratio of rays between configurations).
  const uint32_t cols = opt.quick ? 1266 : 3800, wide = 3 * cols;
  const int rounds = opt.quick ? 2 : 5, frames = opt.quick ? 1 : 3;
  std::vector<Result> results;
  for (const Config& c : {Config{"samples1", cols, 48, 1}, Config{"samples9", cols, 48, 2},
                          Config{"samples25", cols, 48, 3}, Config{"beams9", wide, 144, 1}}) {
    Result r;
    r.config = c;
    r.lidar = std::make_shared<Lidar>(c.name, Mount{0, Pose{}}, SensorTiming{.rate = 5.0, .window = 0.0}, lidar_params(c));
    r.lidar->validate();
    r.rays = r.lidar->rays_per_frame();
    r.frames = frames;
    results.push_back(std::move(r));
  }

  uint64_t frame = 0;
  auto render = [&](Result& r) {
    RenderContext ctx;
    ctx.device = &dev;
    ctx.sensor = 0;
    ctx.frame = frame;
    ctx.stream = noise_stream(opt.seed, "", "lidar");
    ctx.start = ctx.end = double(frame) / 5.0;  // 5 Hz, window 0
    ++frame;
    ctx.scene = &ds;
    ctx.pose_start = ctx.pose_end = pose;
    DeviceFrame out;
    r.lidar->generate(out, ctx);
    dev.queue().finish();
  };

  for (auto& r : results) render(r);  // warm-up: kernel builds, sample buffers
  for (int round = 0; round < rounds; ++round)
    for (auto& r : results) {
      const auto before = dev.stats();
      const auto t0 = Clock::now();
      for (int f = 0; f < r.frames; ++f) render(r);
      const double wall = seconds_since(t0);
      const auto after = dev.stats();
      const double s = stat_of(after, kSamplesKernel).seconds - stat_of(before, kSamplesKernel).seconds;
      const double d = stat_of(after, kReduceKernel).seconds - stat_of(before, kReduceKernel).seconds;
      r.min_samples_s = std::min(r.min_samples_s, s / r.frames);
      r.min_reduce_s = std::min(r.min_reduce_s, d / r.frames);
      if (wall < r.wall) r.wall = wall, r.samples_s = s, r.reduce_s = d;
    }

  const Result& s9 = results[1];
  const Result& b9 = results[3];
  const double ratio = s9.wall / s9.frames / (b9.wall / b9.frames);
  const double trace_ratio = s9.min_samples_s / b9.min_samples_s;
  const double reduce_ratio = s9.min_reduce_s / b9.min_reduce_s;

  StudyReport report("lidar", {"config", "grown", "columns", "channels", "samples_per_beam", "rays_per_frame",
                               "frames", "ms_per_frame", "mrays_per_s", "samples_kernel_ms", "reduce_kernel_ms",
                               "reduce_share"});
  std::cout << std::fixed << std::setprecision(2);
  for (const auto& r : results) {
    const double ms = r.wall / r.frames * 1e3;
    // Not a simulation: the frames' rendering alone (sim_seconds empty).
    report.add({r.config.name, r.config.channels == 48 ? "samples" : "beams", cell(uint64_t(r.config.columns)),
                cell(uint64_t(r.config.channels)), cell(uint64_t(r.lidar->samples_per_beam())), cell(r.rays),
                cell(uint64_t(r.frames)), cell(ms), cell(r.rays_per_s() * 1e-6), cell(r.samples_s / r.frames * 1e3),
                cell(r.reduce_s / r.frames * 1e3), cell(r.reduce_share())},
               Measurement{.sim_seconds = 0, .wall_seconds = r.wall, .rays = double(r.rays) * r.frames,
                           .devices = 1});
    std::cout << "lidar " << r.config.name << ' ' << r.config.columns << 'x' << r.config.channels << " x "
              << r.lidar->samples_per_beam() << ": " << ms << " ms/frame, " << r.rays_per_s() * 1e-6
              << " Mrays/s, samples kernel " << r.samples_s / r.frames * 1e3 << " ms, reduce kernel "
              << r.reduce_s / r.frames * 1e3 << " ms (share " << fmt(100 * r.reduce_share(), 1) << " %)\n";
  }
  const std::string ratio_line = "ratio lidar-samples9-vs-beams9 " + fmt(ratio, 3);
  std::cout << ratio_line << "\n"
            << "samples9/beams9 kernel time: samples kernel " << fmt(trace_ratio, 3) << ", reduce kernel "
            << fmt(reduce_ratio, 3) << "\n";
  std::string shares = "Reduction share of the two kernels' time (reduce / (samples + reduce)):";
  for (const auto& r : results) shares += " " + r.config.name + " " + fmt(100 * r.reduce_share(), 1) + " %;";
  shares.back() = '.';

  std::ostringstream intro;
  intro << "Reference scene (" << info.terrain_triangles + info.tree_triangles << " triangles, "
        << info.instance_count << " instances), lidar 2 m above the ground at the centre; device: " << dev.info().name
        << "; packet width " << dev.packet_width() << (opt.quick ? "; quick run" : "") << ".\n\n"
        << "Timed: `Lidar::generate` (both kernels, output buffers) + queue finish, " << frames
        << " frame(s) per round, " << rounds << " rounds interleaved, best round each; window 0, 5 Hz frame times. "
        << "Not a simulation: `sim_seconds` is empty, `wall_seconds` is the best round's " << frames
        << " frame(s), `rays_per_second` their rays over it. `grown`: the 3800x48 rows grow samples per beam, "
           "beams9 grows beams per scan to the same rays as samples9.";
  const std::string findings = "    " + ratio_line + "          (target <= 1.1)\n\n" +
                               "Per kernel, samples9 / beams9 (best frame each): samples kernel " +
                               fmt(trace_ratio, 3) + ", reduce kernel " + fmt(reduce_ratio, 3) + ".\n\n" + shares +
                               "\n\nThe same comparison inside a 10 s drive (manager, read-back, dynamics): "
                               "`lidar-rays`.";
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "rays_per_frame", .y = "ms_per_frame", .series = "grown", .log_x = true,
                                .log_y = true, .title = "lidar: frame time (Lidar::generate), 3800x48 base",
                                .x_label = "rays per frame", .y_label = "ms per frame"});
  report.write_markdown(opt.out, intro.str(), findings);
  return 0;
}

}  // namespace sensorcl::bench
