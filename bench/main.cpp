// sensorcl-bench: the benchmark runner. One subcommand per study (and `all`);
// each writes <study>.csv and <study>.md under --out.
#include <iostream>

#include "bench/study.hpp"
#include "engine/error.hpp"
#include "samples/cli.hpp"

using namespace sensorcl;

namespace {
const bench::Study kStudies[] = {
    {"raycast", "SensorCL's ray caster against Embree 3 on the same camera and lidar rays", bench::run_raycast},
    {"engine", "the sensor manager on a 16-camera rig: 2x1 vs 1x2 PoCL devices, dynamics overlap", bench::run_engine},
    {"lockstep", "10 IMUs (1 kHz) + 1 GPS (10 Hz) on a 1 kHz dynamics loop: wall time per simulated second", bench::run_lockstep},
    {"lidar", "a 3800x48 lidar at 1, 9 and 25 samples per beam; samples per beam vs beams per scan; cost of the reduction", bench::run_lidar},
};
}

DeviceSet bench::open_one_device(const StudyOptions& opt) {
  DeviceSelector sel;
  sel.kind = parse_device_kind(opt.device_kind);
  sel.max_devices = 1;
  return DeviceSet::open(sel);
}

int main(int argc, char** argv) {
  std::string summary = "Reproduces SensorCL's scaling studies. Studies:\n";
  for (const auto& s : kStudies) summary += "  " + std::string(s.name) + ": " + s.summary + "\n";
  summary += "  all: every study in turn";
  cli::CommandLine cl("sensorcl-bench", summary);
  bench::StudyOptions opt;
  std::string study, out = opt.out.string();
  cl.positional("STUDY", "which study to run (see above)", &study);
  cl.option("--out", "DIR", "output directory (default out/bench)", &out);
  cl.flag("--quick", "a short run (seconds), for CI", &opt.quick);
  cl.option("--seed", "N", "seed of the procedural scene (default 1)", &opt.seed);
  cl.option("--device-kind", "KIND", "any, cpu, gpu or accelerator (default any)", &opt.device_kind);
  cl.parse(argc, argv);
  opt.out = out;
  try {
    std::filesystem::create_directories(opt.out);
    int rc = 0;
    bool known = false;
    for (const auto& s : kStudies)
      if (study == s.name || study == "all") {
        known = true;
        rc |= s.run(opt);
      }
    if (!known) cl.fail("unknown study '" + study + "' (see --help)");
    return rc;
  } catch (const Error& e) {
    std::cerr << "sensorcl-bench: " << e.what() << "\n";
    return 1;
  }
}
