// sensorcl: the command line.
//
//   sensorcl run SCENARIO.json [--out DIR] [--seconds S] [--seed N] [--devices N]
//                              [--format mcap,files] [--rig RIG.json] [--progress | --no-progress]
//   sensorcl validate FILE...      check scenario and rig files without running them
//   sensorcl presets [NAME]        list the sensor presets, or print one as JSON
//
// run loads the scenario (sensors/scenario/scenario.hpp), runs it
// (sensors/scenario/scenario_run.hpp: files, DIR/run.mcap, plan.txt) and
// prints a summary: frames per sensor, real-time factor, the device plan.
// Options override the file's "run" object. Progress goes to stderr: a bar
// on a terminal (default there), plain lines with --progress otherwise.
//
// Exit status: 0 done; 2 a usage error or a bad file (one line on stderr
// naming the file and JSON path); 1 a failure while running (one line).
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"
#include "sensorcl/sensors/scenario/scenario_run.hpp"

using namespace sensorcl;

namespace {

// What `run` was given; CLI::Option::count() says which options override
// the file's "run" object.
struct RunArgs {
  std::string scenario, out, formats, rig;
  double seconds = 0;
  uint64_t seed = 0;
  unsigned devices = 0;
  bool progress = false, no_progress = false;
  CLI::App* command = nullptr;
  bool given(const char* name) const { return command->count(name) > 0; }
};

int run_command(const RunArgs& a) {
  ScenarioRunOptions options;
  if (a.given("--out")) options.out = a.out;
  if (a.given("--seconds")) options.seconds = a.seconds;
  if (a.given("--seed")) options.seed = a.seed;
  if (a.given("--devices")) options.devices = a.devices;
  if (a.given("--format")) {
    options.files = options.mcap = false;
    std::stringstream list(a.formats);
    std::string f;
    while (std::getline(list, f, ',')) {
      if (f == "files") options.files = true;
      else if (f == "mcap") options.mcap = true;
      else cli::usage_error("sensorcl", "--format: unknown format \"" + f + "\" (mcap, files)");
    }
  }
  options.progress = a.progress || (!a.no_progress && ::isatty(STDERR_FILENO));
  std::unique_ptr<Scenario> scenario;
  try {
    scenario = load_scenario(a.scenario, a.rig);
  } catch (const Error& e) {
    cli::usage_error("sensorcl", e.what());
  }
  try {
    const ScenarioRunSummary summary = run_scenario(*scenario, options);
    std::fputs(summary.describe().c_str(), stdout);
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "sensorcl: %s\n", e.what());
    return 1;
  }
}

int validate_command(const std::vector<std::string>& files) {
  int status = 0;
  for (const std::string& f : files) {
    try {
      std::printf("%s: ok (%s)\n", f.c_str(), validate_file(f).c_str());
    } catch (const Error& e) {
      std::fprintf(stderr, "sensorcl: %s\n", e.what());
      status = 2;
    }
  }
  return status;
}

int presets_command(const std::string& name) {
  if (name.empty()) {
    for (const std::string& n : preset_names()) std::printf("%s\n", n.c_str());
    return 0;
  }
  try {
    std::printf("%s\n", preset_json(name).c_str());
  } catch (const Error& e) {
    cli::usage_error("sensorcl", e.what());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sensorcl: run, check and inspect SensorCL scenario files (schema/sensorcl-1.schema.json)",
               "sensorcl"};
  cli::apply_style(app);
  app.require_subcommand(1);

  RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "run a scenario; outputs under --out (default: the file's run.out)");
  cli::apply_style(*run_cmd);
  run.command = run_cmd;
  run_cmd->add_option("SCENARIO", run.scenario, "the scenario file (JSON)")->required();
  run_cmd->add_option("--out", run.out, "output folder")->type_name("DIR");
  cli::add_number(*run_cmd, "--seconds", "S", "simulated seconds (default: the file's run.duration_s)", &run.seconds,
                  cli::Range{1e-9, 1e7});
  cli::add_number(*run_cmd, "--seed", "N", "seed of every sensor's noise (default: the file's)", &run.seed,
                  cli::kAnySeed);
  cli::add_number(*run_cmd, "--devices", "N", "use the first N OpenCL devices (default: the file's; 0 all)",
                  &run.devices, cli::Range{0u, 1024u});
  run_cmd->add_option("--format", run.formats, "what to write: mcap, files or mcap,files (default: the file's)")
      ->type_name("LIST");
  run_cmd->add_option("--rig", run.rig, "a rig file that replaces the scenario's rig")->type_name("FILE");
  run_cmd->add_flag("--progress", run.progress, "report progress on stderr (default on a terminal)");
  run_cmd->add_flag("--no-progress", run.no_progress, "no progress report");

  std::vector<std::string> validate_files;
  CLI::App* validate_cmd = app.add_subcommand("validate", "check scenario and rig files without running them");
  cli::apply_style(*validate_cmd);
  validate_cmd->add_option("FILE", validate_files, "scenario or rig files")->required();

  std::string preset;
  CLI::App* presets_cmd = app.add_subcommand("presets", "list the sensor presets, or print one as JSON");
  cli::apply_style(*presets_cmd);
  presets_cmd->add_option("NAME", preset, "a preset name");

  cli::parse_or_exit(app, argc, argv);
  if (run_cmd->parsed()) return run_command(run);
  if (validate_cmd->parsed()) return validate_command(validate_files);
  return presets_command(preset);
}
