// Study `lidar-rays` (report Figure 4.6): one 5 Hz lidar (bench/lidar_config)
// on the vehicle driving through the reference scene (bench/drive), its total
// rays per frame grown from about 10^3 to 10^7 in two ways:
//
//   beams            1 sample per beam; beams grown as columns x channels at
//                    the 3800:48 aspect (4 to 336 channels)
//   samples-3800x48  3800x48 beams; sample radius 1..4 (1, 9, 25, 49 samples
//                    per beam, (2r - 1)^2)
//   samples-317x4    317x4 beams (the smallest beam scan); radius 1..6 (up to
//                    121 samples per beam, the lidar's limit), so the samples
//                    way covers the low decades too
//
// SensorCL caps a beam at 121 samples, so one fixed beam count spans two
// decades: the samples way is two lines at two beam counts. The beam scans at
// 48, 144, 240 and 336 channels trace exactly the rays of 3800x48 at 1, 9, 25
// and 49 samples; each such pair runs back to back and gives a ratio line
// (samples / beams, wall time for the same simulated seconds).
//
// Timed per configuration: `sim_seconds` of the drive (dynamics at 100 Hz,
// rendering, read-back and delivery of every frame) after a 0.25 s warm-up
// that renders the first frame (kernel builds, sample buffers). The rolling
// scan's collection window is the full period, 0.2 s.
#include <algorithm>
#include <cmath>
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

struct Config {
  std::string series;
  uint32_t columns, channels, radius;
  int twin = -1;  // index of the config with the same rays in the other way
};

// 3800 x 48 scaled to `channels` channels: columns = channels * 3800 / 48.
Config beams(uint32_t channels) {
  return Config{"beams", uint32_t(std::lround(channels * 3800.0 / 48.0)), channels, 1};
}

std::string fmt(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

}  // namespace

int run_lidar_rays(const StudyOptions& opt) {
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  DeviceSet devices = open_one_device(opt);
  const double sim = study_lidar_seconds(opt);
  const double warmup = 0.25;  // renders frame 0 (window [0, 0.2])

  // Run order: each equal-rays pair back to back, then the rest.
  std::vector<Config> configs;
  auto pair = [&](uint32_t radius, uint32_t channels) {
    configs.push_back(Config{"samples-3800x48", 3800, 48, radius});
    if (radius > 1) {  // at radius 1 the two ways are the same lidar: run once
      configs.push_back(beams(channels));
      configs[configs.size() - 2].twin = int(configs.size() - 1);
    }
  };
  if (opt.quick) {
    pair(1, 48);
    pair(2, 144);
    for (uint32_t ch : {4u, 16u}) configs.push_back(beams(ch));
    for (uint32_t r : {1u, 3u, 6u}) configs.push_back(Config{"samples-317x4", 317, 4, r});
  } else {
    pair(1, 48);
    pair(2, 144);
    pair(3, 240);
    pair(4, 336);
    for (uint32_t ch : {4u, 8u, 16u, 24u, 96u}) configs.push_back(beams(ch));
    for (uint32_t r = 1; r <= 6; ++r) configs.push_back(Config{"samples-317x4", 317, 4, r});
  }
  // samples-3800x48 at radius 1 is also the beams line's 48-channel point.
  configs.push_back(Config{"beams", 3800, 48, 1});
  const size_t shared_point = configs.size() - 1;

  struct Row {
    Config config;
    uint64_t rays = 0, beams = 0;
    uint32_t samples = 0;
    DriveResult drive;
    double cpu_seconds = 0;  // process CPU over the timed segment
    double peak_rss = 0;     // MiB
  };
  std::vector<Row> rows(configs.size());
  Progress progress("lidar-rays", configs.size() - 1);
  for (size_t i = 0; i < configs.size(); ++i) {
    const Config& c = configs[i];
    Row& row = rows[i];
    row.config = c;
    const LidarParams params = study_lidar(c.columns, c.channels, c.radius);
    const Lidar probe("probe", Mount{0, Pose{}}, SensorTiming{.rate = kStudyLidarRate}, params);
    probe.validate();
    row.samples = probe.samples_per_beam();
    row.rays = probe.rays_per_frame();
    if (i == shared_point) {  // a copy of the measured samples-3800x48 radius-1 row
      row.drive = rows[0].drive;
      row.cpu_seconds = rows[0].cpu_seconds;
      row.peak_rss = rows[0].peak_rss;
    } else {
      progress.step(c.series + " " + std::to_string(c.columns) + "x" + std::to_string(c.channels) + " x" +
                    std::to_string(row.samples));
      const DriveSpec spec{.sim_seconds = sim, .warmup_seconds = warmup,
                           .start = reference_start(info, warmup + sim), .seed = opt.seed};
      Drive drive(scene, devices, spec);
      drive.add(std::make_shared<Lidar>("lidar", Mount{drive.vehicle(), Pose{}},
                                        SensorTiming{.rate = kStudyLidarRate, .window = 1.0 / kStudyLidarRate},
                                        params));
      // CPU seconds from the first timed step (the hook runs after each world step) to the end of run().
      double cpu0 = -1;
      drive.on_step([&](double t) {
        if (cpu0 < 0 && t > warmup + 0.5 * spec.dt) cpu0 = process_cpu_seconds();
      });
      reset_peak_rss();
      row.drive = drive.run();
      row.cpu_seconds = cpu0 < 0 ? 0.0 : process_cpu_seconds() - cpu0;  // 0: no step was timed
      row.peak_rss = peak_rss_mib();
    }
    row.beams = uint64_t(c.columns) * c.channels;
  }

  // Table: by series, then by rays.
  std::vector<size_t> order(rows.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto rank = [](const std::string& s) { return s == "beams" ? 0 : s == "samples-3800x48" ? 1 : 2; };
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const int ra = rank(rows[a].config.series), rb = rank(rows[b].config.series);
    return ra != rb ? ra < rb : rows[a].rays < rows[b].rays;
  });
  StudyReport report("lidar-rays", {"series", "columns", "channels", "sample_radius", "samples_per_beam", "beams",
                                    "rays_per_frame", "frames", "ms_per_frame", "cpu_seconds", "peak_rss_mib",
                                    "setup_seconds"});
  std::cout << std::fixed << std::setprecision(3);
  for (size_t i : order) {
    const Row& r = rows[i];
    const Measurement& m = r.drive.measurement;
    const double ms = r.drive.frames ? m.wall_seconds / double(r.drive.frames) * 1e3 : 0.0;
    report.add({r.config.series, cell(uint64_t(r.config.columns)), cell(uint64_t(r.config.channels)),
                cell(uint64_t(r.config.radius)), cell(uint64_t(r.samples)), cell(r.beams), cell(r.rays),
                cell(r.drive.frames), cell(ms), cell(r.cpu_seconds), cell(r.peak_rss), cell(r.drive.setup_seconds)},
               m);
    std::cout << "lidar-rays " << r.config.series << ' ' << r.config.columns << 'x' << r.config.channels << " x "
              << r.samples << ": " << r.rays << " rays/frame, " << m.wall_per_sim_second()
              << " wall s per sim s, " << fmt(ms, 2) << " ms/frame, " << fmt(m.rays_per_second() * 1e-6, 2)
              << " Mrays/s\n";
  }

  std::string findings = "Equal rays per frame, the two ways back to back (wall time for the same simulated "
                         "seconds, samples / beams; -cpu: the process's CPU seconds):\n\n";
  for (const Row& r : rows) {
    if (r.config.twin < 0) continue;
    const Row& b = rows[size_t(r.config.twin)];
    const double ratio = r.drive.measurement.wall_seconds / b.drive.measurement.wall_seconds;
    const std::string name =
        "ratio lidar-rays-samples" + std::to_string(r.samples) + "-vs-beams" + std::to_string(r.samples);
    const std::string line = name + " " + fmt(ratio, 3);
    const std::string cpu_line = name + "-cpu " + fmt(r.cpu_seconds / b.cpu_seconds, 3);
    std::cout << line << "\n" << cpu_line << "\n";
    findings += "    " + cpu_line + "\n";
    findings += "    " + line + "    (" + std::to_string(r.config.columns) + "x" + std::to_string(r.config.channels) +
                " x " + std::to_string(r.samples) + " against " + std::to_string(b.config.columns) + "x" +
                std::to_string(b.config.channels) + " x 1, " + std::to_string(r.rays) + " rays)\n";
  }
  // Log-log slope between the two largest configurations of each line (1:
  // cost linear in rays; well below 1: fixed costs dominate).
  findings += "\nLog-log slope of wall time (and of CPU seconds) against rays between each line's two largest "
              "points (1 = linear in rays), and wall s per simulated s at its smallest:\n\n";
  for (const std::string series : {"beams", "samples-3800x48", "samples-317x4"}) {
    std::vector<const Row*> line;
    for (size_t i : order)
      if (rows[i].config.series == series) line.push_back(&rows[i]);
    if (line.size() < 2) continue;
    const Row &a = *line[line.size() - 2], &b = *line.back();
    const double log_rays = std::log(double(b.rays) / double(a.rays));
    const double slope = std::log(b.drive.measurement.wall_seconds / a.drive.measurement.wall_seconds) / log_rays;
    const double cpu_slope = std::log(b.cpu_seconds / a.cpu_seconds) / log_rays;
    const std::string text = series + ": slope " + fmt(slope, 2) + " (CPU seconds " + fmt(cpu_slope, 2) + ", " +
                             std::to_string(a.rays) + " to " +
                             std::to_string(b.rays) + " rays); smallest (" + std::to_string(line[0]->rays) +
                             " rays) " + fmt(line[0]->drive.measurement.wall_per_sim_second(), 3) +
                             " wall s per sim s";
    std::cout << "lidar-rays " << text << "\n";
    findings += "- " + text + "\n";
  }
  findings += "\nThe `lidar` study times `Lidar::generate` alone (no manager, read-back or dynamics) and splits it "
              "into the samples and reduce kernels: its `ratio lidar-samples9-vs-beams9` is the same comparison "
              "on rendering alone.";

  std::ostringstream intro;
  intro << "One " << kStudyLidarRate << " Hz lidar on a vehicle driving +x at 10 m/s through the reference scene ("
        << info.terrain_triangles + info.tree_triangles << " triangles), " << sim << " simulated s per configuration"
        << " after a " << warmup << " s warm-up" << (opt.quick ? "; quick run" : "")
        << ". Rolling scan, window 0.2 s; 48-channel elevations -30.67..+10.67 deg scaled to the channel count; "
           "strongest return, no noise. Series `beams`: 1 sample per beam, columns x channels grown at 3800:48; "
           "`samples-*`: fixed beams, sample radius grown ((2r-1)^2 samples per beam, at most 121). The "
           "`beams` 3800x48 row is the `samples-3800x48` radius-1 measurement (the same lidar), listed in both. "
           "`cpu_seconds`: user + system CPU of the whole process over the timed segment; `peak_rss_mib`: peak "
           "resident set during the configuration.";
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "rays_per_frame", .y = "wall_per_sim_second", .series = "series",
                                .log_x = true, .log_y = true,
                                .title = "lidar-rays: one 5 Hz lidar, rays per frame (report Fig. 4.6)",
                                .x_label = "rays per frame", .y_label = "wall s per simulated s"});
  report.write_markdown(opt.out, intro.str(), findings);
  return 0;
}

}  // namespace sensorcl::bench
