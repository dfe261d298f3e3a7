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
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"
#include "sensorcl/sensors/scenario/scenario_run.hpp"

using namespace sensorcl;

namespace {

[[noreturn]] void usage_error(const std::string& reason) {
  std::fprintf(stderr, "sensorcl: %s\n", reason.c_str());
  std::exit(2);
}

// The first line of a CLI11 message, without its trailing full stop.
std::string first_line(const std::string& text) {
  std::string line = text.substr(0, text.find('\n'));
  return line;
}

struct RunArgs {
  std::string scenario;
  std::optional<std::string> out, formats, rig;
  std::optional<double> seconds;
  std::optional<std::string> seed;  // read as text: "-1" and "1e300" are errors, not 2^64 - 1
  std::optional<unsigned> devices;
  bool progress = false, no_progress = false;
};

uint64_t parse_seed(const std::string& text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos)
    usage_error("--seed: expected an integer in [0, 2^64 - 1], got \"" + text + "\"");
  try {
    return std::stoull(text);
  } catch (const std::exception&) {
    usage_error("--seed: " + text + " is out of range [0, 2^64 - 1]");
  }
}

int run_command(const RunArgs& a) {
  ScenarioRunOptions options;
  if (a.out) options.out = *a.out;
  if (a.seconds) options.seconds = *a.seconds;
  if (a.seed) options.seed = parse_seed(*a.seed);
  if (a.devices) options.devices = *a.devices;
  if (a.formats) {
    options.files = options.mcap = false;
    std::stringstream list(*a.formats);
    std::string f;
    while (std::getline(list, f, ',')) {
      if (f == "files") options.files = true;
      else if (f == "mcap") options.mcap = true;
      else usage_error("--format: unknown format \"" + f + "\" (mcap, files)");
    }
  }
  options.progress = a.progress || (!a.no_progress && ::isatty(STDERR_FILENO));
  std::unique_ptr<Scenario> scenario;
  try {
    scenario = load_scenario(a.scenario, a.rig.value_or(""));
  } catch (const Error& e) {
    usage_error(e.what());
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
    usage_error(e.what());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"sensorcl: run, check and inspect SensorCL scenario files (schema/sensorcl-1.schema.json)",
               "sensorcl"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "help for every subcommand");

  RunArgs run;
  CLI::App* run_cmd = app.add_subcommand("run", "run a scenario; outputs under --out (default: the file's run.out)");
  run_cmd->add_option("scenario", run.scenario, "the scenario file (JSON)")->required();
  run_cmd->add_option("--out", run.out, "output folder")->type_name("DIR");
  run_cmd->add_option("--seconds", run.seconds, "simulated seconds (default: the file's run.duration_s)")
      ->type_name("S")
      ->check(CLI::Range(1e-9, 1e7));
  run_cmd->add_option("--seed", run.seed, "seed of every sensor's noise, 0 .. 2^64-1 (default: the file's)")
      ->type_name("N");
  run_cmd->add_option("--devices", run.devices, "use the first N OpenCL devices (default: the file's; 0 all)")
      ->type_name("N")
      ->check(CLI::Range(0u, 1024u));
  run_cmd->add_option("--format", run.formats, "what to write: mcap, files or mcap,files (default: the file's)")
      ->type_name("LIST");
  run_cmd->add_option("--rig", run.rig, "a rig file that replaces the scenario's rig")->type_name("FILE");
  run_cmd->add_flag("--progress", run.progress, "report progress on stderr (default on a terminal)");
  run_cmd->add_flag("--no-progress", run.no_progress, "no progress report");

  std::vector<std::string> validate_files;
  CLI::App* validate_cmd = app.add_subcommand("validate", "check scenario and rig files without running them");
  validate_cmd->add_option("files", validate_files, "scenario or rig files")->required();

  std::string preset;
  CLI::App* presets_cmd = app.add_subcommand("presets", "list the sensor presets, or print one as JSON");
  presets_cmd->add_option("name", preset, "a preset name");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    usage_error(first_line(e.what()) + " (see --help)");
  }
  if (run_cmd->parsed()) {
    if (run.seconds && !(*run.seconds > 0)) usage_error("--seconds must be > 0");
    return run_command(run);
  }
  if (validate_cmd->parsed()) return validate_command(validate_files);
  return presets_command(preset);
}
