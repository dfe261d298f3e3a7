// Study `weather`: what the scene's atmosphere costs a lidar frame. One 10 Hz
// lidar (1800 x 32 beams, 1 or 9 samples per beam, strongest return) drives
// the reference scene clear, in rain (extinction; its drops hardly ever clear
// the threshold), in snow (extinction, a flake drawn per beam) and in fog
// (extinction, the soft-return table looked up per beam), configurations interleaved
// round by round, the best round of each kept; `ratio weather-<kind>-vs-clear-
// <samples>` is wall time over the clear run's. It also counts what the fog
// does to the returns: surface returns kept, atmospheric (fog or flake)
// returns added.
#include <iostream>
#include <memory>

#include "bench/drive.hpp"
#include "bench/lidar_config.hpp"
#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/lidar.hpp"

namespace sensorcl::bench {
namespace {

struct Weather {
  const char* name;
  Atmosphere atmosphere;
};

std::vector<Weather> weathers() {
  Atmosphere rain, snow, fog;
  rain.rain_rate = 10;
  snow.snow_rate = 2;
  fog.fog_visibility = 50;
  return {{"clear", Atmosphere{}}, {"rain", rain}, {"snow", snow}, {"fog", fog}};
}

}  // namespace

int run_weather(const StudyOptions& opt) {
  Scene scene;
  const ReferenceSceneInfo info = build_reference_scene(scene, opt.seed);
  DeviceSet devices = open_one_device(opt);
  const double sim = opt.sim(2.0, 0.3), warmup = 0.15;
  const int rounds = opt.quick ? 1 : 3;
  const std::vector<Weather> kinds = weathers();
  const std::vector<uint32_t> radii = {1, 2};
  struct Cell {
    double wall = INFINITY;
    DriveResult best;
    double surface = 0, fog = 0;  // returns per frame
  };
  std::vector<std::vector<Cell>> cells(radii.size(), std::vector<Cell>(kinds.size()));
  Progress progress("weather", rounds * radii.size() * kinds.size());
  for (int round = 0; round < rounds; ++round)
    for (size_t r = 0; r < radii.size(); ++r)
      for (size_t k = 0; k < kinds.size(); ++k) {
        progress.step(std::string(kinds[k].name) + " radius " + std::to_string(radii[r]));
        scene.set_atmosphere(kinds[k].atmosphere);
        const DriveSpec spec{.sim_seconds = sim, .warmup_seconds = warmup,
                             .start = reference_start(info, warmup + sim), .seed = opt.seed};
        Drive drive(scene, devices, spec);
        LidarParams p = study_lidar(1800, 32, radii[r]);
        auto lidar = std::make_shared<Lidar>("lidar", Mount{drive.vehicle(), Pose{}}, SensorTiming{.rate = 10}, p);
        drive.add(lidar);
        const DriveResult result = drive.run();
        Cell& c = cells[r][k];
        if (result.measurement.wall_seconds < c.wall) {
          c.wall = result.measurement.wall_seconds;
          c.best = result;
          if (auto f = lidar->output().newest()) {
            c.surface = c.fog = 0;
            for (const LidarPoint& pt : lidar_points(*f)) (pt.instance == kNoLidarId ? c.fog : c.surface) += 1;
          }
        }
      }
  StudyReport report("weather", {"weather", "samples_per_beam", "frames", "ms_per_frame", "surface_returns",
                                 "atmosphere_returns"});
  std::string findings = "Wall time against the clear run of the same lidar, best of " + std::to_string(rounds) +
                         " interleaved rounds:\n\n";
  for (size_t r = 0; r < radii.size(); ++r) {
    const uint32_t samples = (2 * radii[r] - 1) * (2 * radii[r] - 1);
    for (size_t k = 0; k < kinds.size(); ++k) {
      const Cell& c = cells[r][k];
      const Measurement& m = c.best.measurement;
      const double ms = c.best.frames ? m.wall_seconds / double(c.best.frames) * 1e3 : 0.0;
      report.add({kinds[k].name, cell(uint64_t(samples)), cell(c.best.frames), cell(ms), cell(c.surface), cell(c.fog)},
                 m);
      std::cout << "weather " << kinds[k].name << " x" << samples << ": " << fixed(ms, 2) << " ms/frame, "
                << uint64_t(c.surface) << " surface and " << uint64_t(c.fog) << " atmospheric returns in the last frame\n";
      if (k == 0) continue;
      const std::string line = std::string("ratio weather-") + kinds[k].name + "-vs-clear-" +
                               std::to_string(samples) + " " + fixed(c.wall / cells[r][0].wall, 3);
      std::cout << line << "\n";
      findings += "    " + line + "\n";
    }
  }
  const std::string intro =
      "One 10 Hz lidar of 1800 x 32 beams (1 or 9 samples per beam) on the vehicle driving +x at 10 m/s through the "
      "reference scene, " + fixed(sim, 2) + " simulated s per configuration after a " + fixed(warmup, 2) +
      " s warm-up" + (opt.quick ? "; quick run" : "") +
      ". Weather: clear; rain 10 mm/h (extinction 0.040 /m); snow 2 mm/h melted (extinction " +
      fixed(weathers()[2].atmosphere.lidar_extinction(), 4) + " /m and its flakes); fog of 50 m visibility "
      "(extinction 0.060 /m and the soft returns of Hahner et al.). Returns counted in the last frame of the best round.";
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "samples_per_beam", .y = "wall_per_sim_second", .series = "weather",
                                .title = "weather: a lidar's frame cost, clear, rain, snow and fog",
                                .x_label = "samples per beam", .y_label = "wall s per simulated s"});
  report.write_markdown(opt.out, intro, findings);
  return 0;
}

}  // namespace sensorcl::bench
