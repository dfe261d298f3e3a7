// Study `lidar-count` (report Figure 4.7): 1, 2, 4, ..., 256 lidars of
// 3800x48 (bench/lidar_config, 1 sample per beam) at 5 Hz on the vehicle
// driving through the reference scene (bench/drive), all in one manager on
// one device. The lidars sit on a 16 x 16 grid of 5 cm on the roof, each
// turned by 360/256 deg from the last, so no two trace the same rays.
//
// The target: wall time per lidar at 256 within 10 % of that at 8
// (no per-sensor cost growing with the count). The 8-lidar rig runs right
// before and right after the largest count, and the ratio takes the mean of
// the two, so a drift of the shared machine's load cancels:
//   ratio lidar-count-256-vs-8 = (T_256 / 256) / (mean T_8 / 8)
// The same ratio of process CPU seconds (all threads, PoCL's included) is
// printed beside it: other processes' load moves wall time much more than it.
// With --max-count below 256 (or --quick) the line names the largest count
// that ran, against 8 above 8 lidars, else against 1.
//
// Memory: every lidar's frame (range, intensity and 8-float points, 7.3 MB
// at 3800x48) is in flight at once at each 5 Hz tick; the CSV gives the peak
// resident set of each configuration (VmHWM, reset before it where the
// kernel allows, else the process's peak so far, which the ascending sweep
// makes the same thing).
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "bench/drive.hpp"
#include "bench/lidar_config.hpp"
#include "bench/process_stats.hpp"
#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/scene/procedural.hpp"

namespace sensorcl::bench {
namespace {

constexpr uint32_t kColumns = 3800, kChannels = 48;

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
  const double sim = study_lidar_seconds(opt);
  const double warmup = 0.25;  // renders frame 0 (window [0, 0.2])
  const int max_full = opt.quick ? 8 : 256;

  std::vector<int> sweep;
  for (int n = 1; n <= max_full && opt.count_allowed(uint64_t(n)); n *= 2) sweep.push_back(n);
  const int largest = sweep.back();
  const bool repeat_ref = largest > 8;  // 8 right before and right after the largest
  const int ref = repeat_ref ? 8 : 1;
  struct Run {
    int lidars;
    bool repeat;
  };
  std::vector<Run> runs;
  for (int n : sweep)
    if (!(repeat_ref && n == 8)) runs.push_back({n, false});
  if (repeat_ref) {
    runs.insert(runs.end() - 1, Run{8, false});
    runs.push_back({8, true});
  }

  StudyReport report("lidar-count", {"pass", "lidars", "columns", "channels", "rays_per_lidar_frame", "frames",
                                     "wall_per_lidar_seconds", "ms_per_lidar_frame", "cpu_seconds",
                                     "cpu_per_lidar_seconds", "peak_rss_mib", "setup_seconds"});
  Progress progress("lidar-count", runs.size());
  bool rss_reset = true;
  double ref_sum = 0, ref_cpu_sum = 0, largest_per_lidar = 0, largest_cpu_per_lidar = 0;
  int ref_runs = 0;
  struct Row {
    Run run;
    std::vector<std::string> cells;
    Measurement m;
  };
  std::vector<Row> rows;
  std::cout << std::fixed << std::setprecision(3);
  for (const Run& run : runs) {
    const int n = run.lidars;
    const bool repeat = run.repeat;
    progress.step(std::to_string(n) + " lidar" + (n > 1 ? "s" : "") + (repeat ? " (repeat)" : ""));
    rss_reset &= reset_peak_rss();
    uint64_t rays_per_frame = 0;
    DriveResult r;
    double cpu0 = -1, cpu = 0;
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
      // CPU seconds of the timed segment: from its first step (the hook runs
      // after each world step) to the end of run().
      drive.on_step([&](double t) {
        if (cpu0 < 0 && t > warmup + 0.5 * spec.dt) cpu0 = process_cpu_seconds();
      });
      r = drive.run();
      cpu = cpu0 < 0 ? 0.0 : process_cpu_seconds() - cpu0;  // 0: no step was timed
    }
    const Measurement& m = r.measurement;
    const double per_lidar = m.wall_seconds / n;
    const double ms_frame = r.frames ? m.wall_seconds / double(r.frames) * 1e3 : 0.0;
    const double rss = peak_rss_mib();
    rows.push_back({run,
                    {repeat ? "repeat" : "sweep", cell(uint64_t(n)), cell(uint64_t(kColumns)),
                     cell(uint64_t(kChannels)), cell(rays_per_frame), cell(r.frames), cell(per_lidar), cell(ms_frame),
                     cell(cpu), cell(cpu / n), cell(rss), cell(r.setup_seconds)},
                    m});
    std::cout << "lidar-count " << n << (repeat ? " (repeat)" : "") << ": " << m.wall_seconds << " wall s for "
              << m.sim_seconds << " sim s, " << per_lidar << " s per lidar, " << fmt(ms_frame, 2)
              << " ms per lidar frame, " << fmt(m.rays_per_second() * 1e-6, 2) << " Mrays/s, " << cpu / n
              << " CPU s per lidar, peak RSS "
              << fmt(rss, 0) << " MiB\n";
    if (n == ref) ref_sum += per_lidar, ref_cpu_sum += cpu / n, ++ref_runs;
    if (n == largest && !repeat) largest_per_lidar = per_lidar, largest_cpu_per_lidar = cpu / n;
  }
  // The table in sweep order (the plot's lines), the repeat last.
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return a.run.repeat != b.run.repeat ? b.run.repeat : a.run.lidars < b.run.lidars;
  });
  for (auto& row : rows) report.add(std::move(row.cells), row.m);

  const double ratio = largest_per_lidar / (ref_sum / ref_runs);
  const double cpu_ratio = largest_cpu_per_lidar / (ref_cpu_sum / ref_runs);
  const std::string name = "ratio lidar-count-" + std::to_string(largest) + "-vs-" + std::to_string(ref);
  const std::string ratio_line = name + " " + fmt(ratio, 3);
  const std::string cpu_line = name + "-cpu " + fmt(cpu_ratio, 3);
  std::cout << ratio_line << "\n" << cpu_line << "\n";
  std::string findings = "Wall time per lidar at " + std::to_string(largest) + " lidars against " +
                         std::to_string(ref) + " (" + std::to_string(ref_runs) +
                         " run(s) of the reference count, mean; the issue's target is the 256-vs-8 line within "
                         "1 +- 0.1), in wall time and in the process's CPU seconds:\n\n    " + ratio_line +
                         "\n    " + cpu_line + "\n";
  if (!rss_reset)
    findings += "\npeak_rss_mib is the process's peak so far (this kernel refused to reset it per configuration).\n";

  std::ostringstream intro;
  intro << "1 to " << largest << " lidars of " << kColumns << "x" << kChannels << " (1 sample per beam, "
        << kStudyLidarRate << " Hz, rolling scan, window 0.2 s) on a vehicle driving +x at 10 m/s through the "
        << "reference scene (" << info.terrain_triangles + info.tree_triangles << " triangles), one manager, one "
        << "device; " << sim << " simulated s per configuration after a " << warmup << " s warm-up"
        << (opt.quick ? "; quick run (up to 8 lidars)" : "")
        << (opt.max_count ? "; --max-count " + std::to_string(opt.max_count) : std::string())
        << (repeat_ref ? ". The 8-lidar rig runs right before the largest count and again (row `repeat`) right "
                         "after it"
                       : "")
        << ". `cpu_seconds`: user + system CPU of the whole process over the timed segment. `peak_rss_mib`: the "
           "process's peak resident set during the configuration (freed memory handed back and the peak reset "
           "before it).";
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "lidars", .y = "wall_seconds", .series = "pass", .log_x = true, .log_y = true,
                                .title = "lidar-count: 3800x48 lidars at 5 Hz (report Fig. 4.7), " + cell(sim) +
                                         " simulated s",
                                .x_label = "lidars", .y_label = "wall s"});
  report.write_markdown(opt.out, intro.str(), findings);
  return 0;
}

}  // namespace sensorcl::bench
