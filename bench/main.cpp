// sensorcl-bench: the benchmark runner. One subcommand per study (and `all`);
// each writes <study>.csv, <study>.png and <study>.md under --out.
#include <cmath>
#include <iostream>
#include <limits>

#include "bench/study.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/cli.hpp"

using namespace sensorcl;

namespace {
const bench::Study kStudies[] = {
    {"raycast", "SensorCL's ray caster against Embree 3 on the same camera and lidar rays", bench::run_raycast},
    {"engine", "the sensor manager on a 16-camera rig: 2x1 vs 1x2 PoCL devices, dynamics overlap", bench::run_engine},
    {"lockstep", "10 IMUs (1 kHz) + 1 GPS (10 Hz) on a 1 kHz dynamics loop: wall time per simulated second", bench::run_lockstep},
    {"lidar", "a 3800x48 lidar at 1, 9 and 25 samples per beam; samples per beam vs beams per scan; cost of the reduction", bench::run_lidar},
    {"devices", "a heavy rig (4 shaded cameras at 30 Hz, 4 lidars at 10 Hz) on 1..N devices: speed-up and plans", bench::run_devices},
    {"rig", "real-time factor of the reference rig: HDL-32E 10 Hz, 1280x720 camera 30 Hz, GPS 10 Hz, IMU 100 Hz", bench::run_rig},
    {"lidar-rays", "one 5 Hz lidar, 10^3 to 10^7 rays per frame as beams per scan and as samples per beam (Fig. 4.6)", bench::run_lidar_rays},
    {"lidar-count", "1 to 256 lidars of 3800x48 at 5 Hz on the vehicle (Fig. 4.7); wall time per lidar, 256 vs 8", bench::run_lidar_count},
    {"camera-noise", "one 30 Hz camera, 160x90 .. 5120x2880, with and without pixel-dependent noise, ColorChecker scene (Fig. 3.7)", bench::run_camera_noise},
    {"camera-size", "one 30 Hz camera, 160x90 .. 5120x2880, on the vehicle in the reference scene (Fig. 3.8)", bench::run_camera_size},
    {"camera-supersample", "one 30 Hz 640x360 camera, supersampling 1 .. 8 (1 .. 64 samples per pixel) (Fig. 3.9)", bench::run_camera_supersample},
    {"camera-count", "1 .. 256 cameras of 1280x720 at 30 Hz on the vehicle in the reference scene (Fig. 3.10)", bench::run_camera_count},
    {"radar", "a radar against a one-sample-per-beam lidar of the same rays (3k to 46k), back to back", bench::run_radar},
    {"weather", "a lidar's frame cost clear, in rain and in fog (1 and 9 samples per beam); fog returns", bench::run_weather},
    {"camera-chain", "the 1280x720 camera's noise and sRGB encoding, fused into one pass and as two passes", bench::run_camera_chain},
    {"camera-budget", "the 1280x720 sunlit FOV camera's frame against Embree 16-wide packets on the same primary and shadow rays", bench::run_camera_budget},
    {"ranks", "mpirun -np 1..N sensorcl run, one core per rank, on four 9-sample lidars: speed-up, bytes per scene update", bench::run_ranks},
};
}

DeviceSet bench::open_one_device(const StudyOptions& opt) {
  DeviceSelector sel;
  sel.kind = parse_device_kind(opt.device_kind);
  sel.max_devices = 1;
  return DeviceSet::open(sel);
}

int main(int argc, char** argv) {
  std::string summary = "Reproduces the report's scaling studies with SensorCL. Studies:\n";
  for (const auto& s : kStudies) summary += "  " + std::string(s.name) + ": " + s.summary + "\n";
  summary += "  all: every study in turn\n"
             "Each writes STUDY.csv, STUDY.png and STUDY.md under --out.";
  cli::CommandLine cl("sensorcl-bench", summary);
  bench::StudyOptions opt;
  std::string study, out = opt.out.string();
  double sim_seconds = 0;
  uint64_t max_count = 0, max_pixels = 0;
  bool list = false;
  cl.positional("STUDY", "which study to run (see above)", &study, false);
  cl.option("--out", "DIR", "output directory (default out/bench)", &out);
  cl.flag("--quick", "a short run of every configuration class (seconds), for CI", &opt.quick);
  cl.option("--sim-seconds", "S", "simulated seconds per configuration (default: the study's, 10 for the report's)",
            &sim_seconds, cli::Range{1e-3, 1e6});
  const cli::Range<uint64_t> positive{1, std::numeric_limits<uint64_t>::max()};
  cl.option("--max-count", "N", "run only sensor counts <= N", &max_count, positive);
  cl.option("--max-pixels", "N", "run only camera images of <= N pixels (samples included)", &max_pixels, positive);
  cl.option("--seed", "N", "seed of the procedural scene and the sensors' noise (default 1)", &opt.seed,
            cli::kAnySeed);
  cl.option("--device-kind", "KIND", "any, cpu, gpu or accelerator (default any)", &opt.device_kind);
  cl.flag("--list", "print the study names, one per line, and exit", &list);
  cl.parse(argc, argv);
  if (list) {
    for (const auto& s : kStudies) std::cout << s.name << "\n";
    return 0;
  }
  if (study.empty()) cl.fail("missing argument STUDY (see --help)");
  cl.require("--device-kind", [&] { (void)parse_device_kind(opt.device_kind); });
  opt.sim_seconds = sim_seconds;
  opt.max_count = max_count;
  opt.max_pixels = max_pixels;
  opt.out = out;
  bool known = study == "all";
  for (const auto& s : kStudies) known |= study == s.name;
  if (!known) cl.fail("unknown study '" + study + "' (see --help)");
  return cl.run([&] {
    cli::output_directory(opt.out);
    int rc = 0;
    for (const auto& s : kStudies) {
      if (study != s.name && study != "all") continue;
      try {
        rc |= s.run(opt);
      } catch (const std::exception& e) {  // the next study may still run
        std::cerr << "sensorcl-bench " << s.name << ": " << e.what() << "\n";
        rc |= 1;
      }
    }
    return rc;
  });
}
