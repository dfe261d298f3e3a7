// Study `lidar-count` (report Figure 4.7): 1, 2, 4, ..., 256 lidars of
// 3800x48 (bench/lidar_config, 1 sample per beam) at 5 Hz on the vehicle
// driving through the reference scene (bench/drive), all in one manager on
// one device. The lidars sit on a 16 x 16 grid of 5 cm on the roof, each
// turned by 360/256 deg from the last, so no two trace the same rays.
//
// The target: wall time per lidar at 256 within 10 % of that at 8
// (no per-sensor cost growing with the count). The 8-lidar rig runs twice,
// in the sweep and again right after the largest count, and the ratio takes
// the mean of the two, so a slow drift of the shared machine cancels:
//   ratio lidar-count-256-vs-8 = (T_256 / 256) / (mean T_8 / 8)
// With --max-count below 256 (or --quick) the line names the largest count
// that ran, against 8 above 8 lidars, else against 1.
//
// Memory: every lidar's frame (range, intensity and 8-float points, 7.3 MB
// at 3800x48) is in flight at once at each 5 Hz tick; the CSV gives the peak
// resident set of each configuration (VmHWM, reset before it where the
// kernel allows, else the process's peak so far, which the ascending sweep
// makes the same thing).
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "bench/drive.hpp"
#include "bench/lidar_config.hpp"
#include "bench/report.hpp"
#include "bench/study.hpp"
#include "scene/procedural.hpp"

namespace sensorcl::bench {
namespace {

constexpr uint32_t kColumns = 3800, kChannels = 48;

// Resets the peak resident set (Linux: "5" to clear_refs); false if refused.
bool reset_peak_rss() {
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  f.flush();
  return bool(f);
}

// Peak resident set in MiB (VmHWM), 0 where /proc is missing.
double peak_rss_mib() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return 0.0;
}

std::string fmt(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

Pose lidar_mount(int i) {
  Pose m;
  m.position = {0.05 * (i % 16), 0.05 * (i / 16), 0.0};
  m.orientation = Eigen::AngleAxisd(2 * M_PI * i / 256.0, Eigen::Vector3d::UnitZ());
  return m;
}

}  // namespace

int run_lidar_count(const StudyOptions& opt) {
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  DeviceSet devices = open_one_device(opt);
  const double sim = opt.sim(10.0, 0.4);
  const double warmup = 0.25;  // renders frame 0 (window [0, 0.2])
  const int max_full = opt.quick ? 8 : 256;

  std::vector<int> counts;
  for (int n = 1; n <= max_full && opt.count_allowed(uint64_t(n)); n *= 2) counts.push_back(n);
  const int largest = counts.back();
  const bool repeat_ref = largest > 8;  // 8 again after the largest
  const int ref = repeat_ref ? 8 : 1;
  if (repeat_ref) counts.push_back(8);

  StudyReport report("lidar-count", {"pass", "lidars", "columns", "channels", "rays_per_lidar_frame", "frames",
                                     "wall_per_lidar_seconds", "ms_per_lidar_frame", "peak_rss_mib",
                                     "setup_seconds"});
  Progress progress("lidar-count", counts.size());
  bool rss_reset = true;
  double ref_sum = 0, largest_per_lidar = 0;
  int ref_runs = 0;
  std::cout << std::fixed << std::setprecision(3);
  for (size_t k = 0; k < counts.size(); ++k) {
    const int n = counts[k];
    const bool repeat = k + 1 == counts.size() && repeat_ref;
    progress.step(std::to_string(n) + " lidar" + (n > 1 ? "s" : "") + (repeat ? " (repeat)" : ""));
    rss_reset &= reset_peak_rss();
    uint64_t rays_per_frame = 0;
    DriveResult r;
    {
      const DriveSpec spec{.sim_seconds = sim, .warmup_seconds = warmup,
                           .start = reference_start(info, warmup + sim), .seed = opt.seed};
      Drive drive(scene, devices, spec);
      for (int i = 0; i < n; ++i) {
        auto lidar = std::make_shared<Lidar>("lidar" + std::to_string(i), Mount{drive.vehicle(), lidar_mount(i)},
                                             SensorTiming{.rate = kStudyLidarRate, .window = 1.0 / kStudyLidarRate},
                                             study_lidar(kColumns, kChannels, 1));
        lidar->validate();
        rays_per_frame = lidar->rays_per_frame();
        drive.add(std::move(lidar));
      }
      r = drive.run();
    }
    const Measurement& m = r.measurement;
    const double per_lidar = m.wall_seconds / n;
    const double ms_frame = r.frames ? m.wall_seconds / double(r.frames) * 1e3 : 0.0;
    const double rss = peak_rss_mib();
    report.add({repeat ? "repeat" : "sweep", cell(uint64_t(n)), cell(uint64_t(kColumns)), cell(uint64_t(kChannels)),
                cell(rays_per_frame), cell(r.frames), cell(per_lidar), cell(ms_frame), cell(rss),
                cell(r.setup_seconds)},
               m);
    std::cout << "lidar-count " << n << (repeat ? " (repeat)" : "") << ": " << m.wall_seconds << " wall s for "
              << m.sim_seconds << " sim s, " << per_lidar << " s per lidar, " << fmt(ms_frame, 2)
              << " ms per lidar frame, " << fmt(m.rays_per_second() * 1e-6, 2) << " Mrays/s, peak RSS "
              << fmt(rss, 0) << " MiB\n";
    if (n == ref) ref_sum += per_lidar, ++ref_runs;
    if (n == largest && !repeat) largest_per_lidar = per_lidar;
  }

  const double ratio = largest_per_lidar / (ref_sum / ref_runs);
  const std::string ratio_line =
      "ratio lidar-count-" + std::to_string(largest) + "-vs-" + std::to_string(ref) + " " + fmt(ratio, 3);
  std::cout << ratio_line << "\n";
  std::string findings = "Wall time per lidar at " + std::to_string(largest) + " lidars against " +
                         std::to_string(ref) + " (" + std::to_string(ref_runs) +
                         " run(s) of the reference count, mean; the issue's target is the 256-vs-8 line within "
                         "1 +- 0.1):\n\n    " + ratio_line + "\n";
  if (!rss_reset)
    findings += "\npeak_rss_mib is the process's peak so far (this kernel refused to reset it per configuration).\n";

  std::ostringstream intro;
  intro << "1 to " << largest << " lidars of " << kColumns << "x" << kChannels << " (1 sample per beam, "
        << kStudyLidarRate << " Hz, rolling scan, window 0.2 s) on a vehicle driving +x at 10 m/s through the "
        << "reference scene (" << info.terrain_triangles + info.tree_triangles << " triangles), one manager, one "
        << "device; " << sim << " simulated s per configuration after a " << warmup << " s warm-up"
        << (opt.quick ? "; quick run (up to 8 lidars)" : "")
        << (opt.max_count ? "; --max-count " + std::to_string(opt.max_count) : std::string()) << ". Row `repeat`: "
        << "the 8-lidar rig again after the largest count.";
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "lidars", .y = "wall_seconds", .series = "pass", .log_x = true, .log_y = true,
                                .title = "lidar-count: 3800x48 lidars at 5 Hz (report Fig. 4.7), " + cell(sim) +
                                         " simulated s",
                                .x_label = "lidars", .y_label = "wall s"});
  report.write_markdown(opt.out, intro.str(), findings);
  return 0;
}

}  // namespace sensorcl::bench
