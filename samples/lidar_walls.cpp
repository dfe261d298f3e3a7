// lidar_walls: the report's Figure 4.5 experiment. A single lidar beam with
// the HDL-32E's 3 mrad divergence (a 15 cm spot at 50 m) looks along +x at two
// perfectly reflecting walls perpendicular to it, a near wall at 50 m and a far
// wall at 60 m behind it; no power is lost (reflectance 1, no range falloff,
// uniform beam). The near wall covers y > offset: its vertical edge (a gap
// beyond it) slides across the beam spot as the offset goes from -0.12 m to
// +0.12 m in steps of 0.0025 m (97 offsets). For 1, 9 and 81 samples per beam
// (sample_radius 1, 2, 5), strongest return, the range and the relative
// intensity (1 = the whole beam) are recorded at every offset.
//
// One scene and one SensorManager per sample count: the near wall is attached
// to a kinematic body moving along +y at 0.025 m/s, the lidar runs at 10 Hz,
// so frame k sees the edge at offset -0.12 + 0.0025 k.
//
//   lidar_walls [--out DIR]
//
// Outputs:
//   DIR/lidar_walls.csv  offset_m,samples,range_m,intensity  (rows grouped by sample count)
//   DIR/lidar_walls.png  range and intensity against offset, one line per sample count
//   DIR/lidar_walls.gp   the gnuplot script that drew it
// The PNG needs the `gnuplot` binary (scripts/deps.sh installs gnuplot-nox);
// without it the CSV is still written, a message says so, and the exit
// status is 0. Exit 1 on a runtime error, 2 on a usage error.
//
// Expected (uniform beam): 1 sample stays at intensity 1; 9 samples dip to
// 2/3; 81 samples dip to 5/9 (the ideal, infinitely many samples, is 1/2);
// the range switches from 50 to 60 m at the same offset for all three.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/plot.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/lidar.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

constexpr double kNear = 50.0, kFar = 60.0;      // m, wall faces
constexpr double kOffsetFirst = -0.12;           // m
constexpr double kOffsetStep = 0.0025;           // m
constexpr int kOffsets = 97;                     // -0.12 .. +0.12
constexpr double kRate = 10.0;                   // Hz, lidar frames
constexpr double kSpeed = kOffsetStep * kRate;   // m/s of the near wall along +y
constexpr double kDivergence = 3e-3;             // rad, HDL-32E

struct Row {
  double offset;
  uint32_t samples;
  double range, intensity;
};

using plot::have_gnuplot;
using plot::run_gnuplot;
using plot::write_file;

// A perfectly reflecting slab; its face towards the lidar is at local x = -0.5.
Mesh slab(const Eigen::Vector3f& half) {
  Mesh m = make_box(half);
  m.materials[0].lidar_reflectance = 1.0f;
  return m;
}

// One sample count: every offset in one run of one manager.
std::vector<Row> sweep(DeviceSet& devices, uint32_t radius) {
  Scene scene;
  // The near wall's edge lies exactly on its local y = 0 (the box is shifted
  // so that its vertices are at y = 0 and y = 100, both exact in float); the
  // wall covers local y in [0, 100] and z in [-50, 50].
  Mesh near_mesh = slab({0.5f, 50, 50});
  for (auto& p : near_mesh.positions) p.y() += 50.0f;
  const InstanceId near_wall = scene.add_instance(scene.add_mesh(std::move(near_mesh), "near wall"));
  scene.add_instance(scene.add_mesh(slab({0.5f, 100, 100}), "far wall"),
                     Eigen::Affine3f(Eigen::Translation3f(float(kFar) + 0.5f, 0, 0)));

  World world;
  const BodyId lidar_body = world.add_kinematic(Pose{}, ConstantVelocity{});
  Pose wall_start;
  wall_start.position = {0, kOffsetFirst, 0};
  const BodyId wall_body = world.add_kinematic(wall_start, ConstantVelocity{{0, kSpeed, 0}, {0, 0, 0}});

  SensorManager manager(scene, world, devices);
  Pose wall_offset;
  wall_offset.position = {kNear + 0.5, 0, 0};  // face at x = 50 m
  manager.attach_instance(near_wall, wall_body, wall_offset);

  LidarParams p;
  p.columns = 1;
  p.channels = 1;
  p.hfov = 0.01;  // one column: its beam points along +x
  p.vfov_min = p.vfov_max = 0;
  p.min_range = 0.1;
  p.max_range = 200;
  p.sample_radius = radius;
  p.h_divergence = p.v_divergence = kDivergence;
  p.beam_shape = BeamShape::Rectangular;
  p.beam_sigma = 0;     // uniform power across the beam
  p.falloff_range = 0;  // no power loss with range
  p.return_mode = ReturnMode::Strongest;
  auto lidar = std::make_shared<Lidar>("beam", Mount{lidar_body, Pose{}}, SensorTiming{.rate = kRate}, p);
  manager.add_sensor(lidar);

  std::vector<Row> rows;
  const uint32_t samples = lidar->samples_per_beam();
  lidar->output().set_history(1);
  lidar->output().on_frame([&](const Frame& f) {
    if (f.sequence >= uint64_t(kOffsets)) return;
    const Channel* range = f.find("range");
    const Channel* intensity = f.find("intensity");
    if (!range || !intensity) throw Error("lidar frame lacks its range or intensity channel", "lidar_walls");
    rows.push_back({kOffsetFirst + kOffsetStep * double(f.sequence), samples, range->at(0, 0), intensity->at(0, 0)});
  });
  manager.update();  // t = 0: frame 0
  for (int k = 1; k < kOffsets; ++k) {
    world.step(1.0 / kRate);
    manager.update();
  }
  manager.flush();
  if (rows.size() != size_t(kOffsets))
    throw Error("expected " + std::to_string(kOffsets) + " lidar frames, got " + std::to_string(rows.size()),
                "lidar_walls");
  return rows;
}

std::string plot_script(const std::vector<uint32_t>& samples) {
  std::string s =
      "# Report Figure 4.5: range and intensity of the strongest return against the edge offset.\n"
      "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
      "  set terminal pngcairo noenhanced size 900,800\n"
      "} else {\n"
      "  set terminal png noenhanced size 900,800\n"
      "}\n"
      "set output 'lidar_walls.png'\n"
      "set datafile separator ','\n"
      "set multiplot layout 2,1 title 'Two walls at 50 m and 60 m, 3 mrad beam, strongest return (report Figure 4.5)'\n"
      "set grid\nset xrange [-0.12:0.12]\nset xlabel 'edge offset (m)'\n"
      "set ylabel 'range (m)'\nset yrange [48:62]\nset key bottom right\n";
  const char* styles[] = {"lw 2 dt 1 pt 7 ps 0.5", "lw 2 dt 2 pt 5 ps 0.5", "lw 2 dt 3 pt 9 ps 0.5"};
  auto plot = [&](int column) {
    std::string line = "plot ";
    for (size_t i = 0; i < samples.size(); ++i) {
      const std::string n = std::to_string(samples[i]);
      line += (i ? ", " : "") + std::string("'lidar_walls.csv' skip 1 using 1:($2==") + n + "?$" + std::to_string(column) +
              ":1/0) with linespoints " + styles[i % 3] + " title '" + n + (samples[i] == 1 ? " sample'" : " samples'");
    }
    return line + "\n";
  };
  s += plot(3);
  s += "set ylabel 'relative intensity'\nset yrange [0.4:1.05]\nset key bottom right\n";
  s += plot(4);
  s += "unset multiplot\n";
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_arg = "out/lidar_walls";
  cli::CommandLine cmd("lidar_walls",
                       "The report's Figure 4.5: one 3 mrad lidar beam (HDL-32E) at two perfectly reflecting\n"
                       "perpendicular walls at 50 m and 60 m, no power loss. The near wall's edge slides across\n"
                       "the beam spot, offsets -0.12 .. +0.12 m in steps of 0.0025 m; 1, 9 and 81 samples per\n"
                       "beam (sample_radius 1, 2, 5), strongest return. Writes DIR/lidar_walls.csv\n"
                       "(offset_m,samples,range_m,intensity; intensity relative, 1 = whole beam) and with\n"
                       "gnuplot DIR/lidar_walls.png (range and intensity against offset).");
  cmd.option("--out", "DIR", "output directory, created if missing (default out/lidar_walls)", &out_arg);
  cmd.parse(argc, argv);
  if (out_arg.empty()) cmd.fail("--out needs a directory");

  return cmd.run([&] {
    const fs::path out = cli::output_directory(out_arg);

    DeviceSet devices = DeviceSet::open();
    std::printf("lidar_walls: near wall 50 m, far wall 60 m, 3 mrad beam, strongest return; "
                "edge offsets %+.4f .. %+.4f m in steps of %.4f m\n",
                kOffsetFirst, kOffsetFirst + kOffsetStep * (kOffsets - 1), kOffsetStep);
    std::string csv = "offset_m,samples,range_m,intensity\n";
    std::vector<uint32_t> counts;
    for (uint32_t radius : {1u, 2u, 5u}) {
      const std::vector<Row> rows = sweep(devices, radius);
      counts.push_back(rows.front().samples);
      double min_intensity = INFINITY, switch_at = NAN;
      for (size_t i = 0; i < rows.size(); ++i) {
        const Row& r = rows[i];
        char line[128];
        std::snprintf(line, sizeof line, "%.4f,%u,%.6f,%.6f\n", r.offset, r.samples, r.range, r.intensity);
        csv += line;
        if (std::isfinite(r.intensity)) min_intensity = std::min(min_intensity, r.intensity);
        if (i > 0 && std::isnan(switch_at) && rows[i - 1].range < 55 && r.range > 55) switch_at = r.offset;
      }
      std::printf("  %2u sample%s (sample_radius %u): min intensity %.4f, range switches 50 -> 60 m at offset ",
                  rows.front().samples, rows.front().samples == 1 ? " " : "s", radius, min_intensity);
      if (std::isnan(switch_at)) std::printf("(none)\n");
      else std::printf("%+.4f m\n", switch_at);
    }
    write_file(out / "lidar_walls.csv", csv);

    write_file(out / "lidar_walls.gp", plot_script(counts));
    if (!have_gnuplot()) {
      std::printf("gnuplot not found: lidar_walls.png not drawn (install gnuplot-nox, scripts/deps.sh; "
                  "then run `gnuplot lidar_walls.gp` in %s)\n",
                  out.string().c_str());
    } else {
      if (!run_gnuplot(out, "lidar_walls.gp")) throw Error("gnuplot failed on lidar_walls.gp", out.string());
      std::printf("  plot: lidar_walls.png\n");
    }
    std::printf("outputs in %s (lidar_walls.csv, lidar_walls.gp)\n", out.string().c_str());
    return 0;
  });
}
