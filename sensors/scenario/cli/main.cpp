// sensorcl: the command line.
//
//   sensorcl run SCENARIO.json [--out DIR] [--seconds S] [--seed N] [--devices N]
//                              [--format mcap,files] [--rig RIG.json] [--progress | --no-progress]
//   sensorcl sweep SCENARIO.json --seeds A..B [--set KEY=V1|V2 ...] --out DIR
//                  [--variant K] [--jobs J] [--list] and run's --seconds, --devices, --format, --rig, --progress
//   sensorcl validate FILE...      check scenario and rig files without running them
//   sensorcl presets [NAME]        list the sensor presets, or print one as JSON
//
// run loads the scenario (sensors/scenario/scenario.hpp), runs it
// (sensors/scenario/scenario_run.hpp: files, DIR/run.mcap, plan.txt) and
// prints a summary: frames per sensor, real-time factor, the device plan.
// Options override the file's "run" object. Progress goes to stderr: a bar
// on a terminal (default there), plain lines with --progress otherwise.
//
// sweep writes each variant's folder (sensors/scenario/scenario_sweep.hpp)
// and runs it as its own `sensorcl run` process (its summary in run.txt),
// --jobs at a time; --variant K writes and runs variant K only (a job
// array's task), --list prints the variants and runs nothing.
//
// Exit status: 0 done; 2 a usage error or a bad file (one line on stderr
// naming the file and JSON path); 1 a failure while running (one line; for
// sweep, any variant's run failed); 128 + N when signal N (SIGINT, SIGTERM)
// stopped a run: it ends at its next step with every file complete and the
// summary printed (a second signal kills at once).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <csignal>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"
#include "sensorcl/sensors/scenario/scenario_run.hpp"
#include "sensorcl/sensors/scenario/scenario_sweep.hpp"
#ifdef SENSORCL_HAVE_MPI
#include "sensors/scenario/cli/mpi_ranks.hpp"
#endif

extern char** environ;

using namespace sensorcl;

namespace {

// What `run` was given; CLI::Option::count() says which options override
// the file's "run" object.
struct RunArgs {
  std::string scenario, out, formats, rig;
  double seconds = 0;
  uint64_t seed = 0;
  unsigned devices = 0;
  double rank_timeout = 30;
  bool progress = false, no_progress = false;
  CLI::App* command = nullptr;
  bool given(const char* name) const { return command->count(name) > 0; }
};

// The size of the MPI job this process belongs to (its environment, set by
// Open MPI's mpirun or any PMIx launcher); 0 when it was not launched so.
int mpirun_world_size() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "PMI_SIZE"})
    if (const char* v = std::getenv(name)) return std::atoi(v);
  return 0;
}

// The signal that asked the run to stop (0: none). The handler only stores
// it; the run polls it between steps (ScenarioRunOptions::stop).
volatile std::sig_atomic_t stop_signal = 0;

extern "C" void on_stop_signal(int sig) { stop_signal = sig; }

// SIGINT and SIGTERM end the run at its next step instead of killing it
// mid-file (an MCAP without its summary and footer, a frame half written).
// SA_RESETHAND: a second signal kills as usual; SA_RESTART: a system call
// the signal lands in, on any thread, resumes rather than failing with
// EINTR. A signal ignored when we start (nohup, a background job of a
// shell) stays ignored.
void stop_on_signals() {
  for (int sig : {SIGINT, SIGTERM}) {
    struct sigaction old_action {};
    if (sigaction(sig, nullptr, &old_action) != 0 || old_action.sa_handler == SIG_IGN) continue;
    struct sigaction action {};
    action.sa_handler = on_stop_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND | SA_RESTART;
    sigaction(sig, &action, nullptr);
  }
}

// 0 for a run that took its whole duration, else 128 + the signal that
// stopped it, with a line on stderr.
int run_status(const ScenarioRunSummary& summary) {
  if (!summary.stopped) return 0;
  std::fprintf(stderr, "sensorcl: stopped by signal %d at %.2f s; the outputs so far are complete\n",
               int(stop_signal), summary.simulated_s);
  return 128 + int(stop_signal);
}

// `mpirun -np N sensorcl run ...` (sensors/scenario/cli/mpi_ranks.hpp).
int run_ranks(const RunArgs& a, Scenario& scenario, ScenarioRunOptions options) {
#ifdef SENSORCL_HAVE_MPI
  mpi::Session session;
  if (session.rank() != 0) {
    try {
      mpi::serve(session, scenario, options, a.rank_timeout);
      return 0;
    } catch (const Error& e) {
      std::fprintf(stderr, "sensorcl: %s\n", e.what());
      session.abort(1);
    }
  }
  try {
    std::shared_ptr<mpi::Ranks> ranks = mpi::connect_ranks(session, scenario, a.rank_timeout);
    options.remote_devices = mpi::remote_devices(ranks);
    const ScenarioRunSummary summary = run_scenario(scenario, options);
    const mpi::Traffic traffic = mpi::stop_ranks(*ranks);
    std::fputs((summary.describe() + traffic.describe()).c_str(), stdout);
    return run_status(summary);
  } catch (const Error& e) {
    std::fprintf(stderr, "sensorcl: %s\n", e.what());
    session.abort(1);  // other ranks may wait on this one
  }
#else
  (void)a, (void)scenario, (void)options;
  cli::usage_error("sensorcl", "started by mpirun, but this sensorcl was built without MPI (SENSORCL_MPI)");
#endif
}

int run_command(const RunArgs& a) {
  ScenarioRunOptions options;
  stop_on_signals();
  options.stop = [] { return stop_signal != 0; };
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
  if (mpirun_world_size() > 0) return run_ranks(a, *scenario, options);
  try {
    const ScenarioRunSummary summary = run_scenario(*scenario, options);
    std::fputs(summary.describe().c_str(), stdout);
    return run_status(summary);
  } catch (const Error& e) {
    std::fprintf(stderr, "sensorcl: %s\n", e.what());
    return 1;
  }
}

struct SweepArgs {
  RunArgs run;  // scenario, out and the options passed on to each run
  std::string seeds;
  std::vector<std::string> settings;
  int64_t variant = -1;
  unsigned jobs = 1;
  bool list = false;
};

// `sensorcl run FOLDER/scenario.json --out FOLDER` as a child process (the
// folder's scenario.json holds every option), its stdout in FOLDER/run.txt;
// returns its pid.
pid_t spawn_run(const SweepArgs& a, const std::filesystem::path& folder) {
  std::vector<std::string> args = {"sensorcl", "run", (folder / "scenario.json").string(), "--out", folder.string()};
  args.push_back(a.run.progress ? "--progress" : "--no-progress");
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string out = (folder / "run.txt").string();
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw Error(std::string("cannot start a run: ") + std::strerror(rc), folder.string());
  return pid;
}

std::string describe(const SweepVariant& v) {
  std::string d = v.folder() + " seed " + std::to_string(v.seed);
  for (const auto& [key, value] : v.settings) d += " " + key + "=" + value;
  return d;
}

// variants.csv, replaced whole (job-array tasks write the same text at once).
void write_variant_list(const std::filesystem::path& dir, const std::vector<SweepVariant>& variants) {
  std::string text = "index,folder,seed,settings\n";
  for (const SweepVariant& v : variants) {
    std::string settings;
    for (const auto& [key, value] : v.settings) settings += (settings.empty() ? "" : " ") + key + "=" + value;
    text += std::to_string(v.index) + "," + v.folder() + "," + std::to_string(v.seed) + ",\"" + settings + "\"\n";
  }
  const std::filesystem::path tmp = dir / ("variants.csv." + std::to_string(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) throw Error("cannot write", tmp.string());
  }
  std::filesystem::rename(tmp, dir / "variants.csv");
}

int sweep_command(const SweepArgs& a) {
  std::vector<SweepVariant> variants;
  try {
    const auto [first, last] = parse_seed_range(a.seeds);
    std::vector<SweepSetting> settings;
    for (const std::string& s : a.settings) settings.push_back(parse_sweep_setting(s));
    variants = sweep_variants(first, last, settings);
  } catch (const Error& e) {
    cli::usage_error("sensorcl", e.what());
  }
  if (a.variant >= int64_t(variants.size()))
    cli::usage_error("sensorcl", "--variant " + std::to_string(a.variant) + ": the sweep has " +
                                     std::to_string(variants.size()) + " variants (0.." +
                                     std::to_string(variants.size() - 1) + ")");
  if (a.list) {
    for (const SweepVariant& v : variants) std::printf("%s\n", describe(v).c_str());
    return 0;
  }
  if (!std::filesystem::is_regular_file(a.run.scenario))
    cli::usage_error("sensorcl", a.run.scenario + ": scenario file not found");
  const std::filesystem::path dir = a.run.out;
  std::vector<const SweepVariant*> chosen;
  for (const SweepVariant& v : variants)
    if (a.variant < 0 || int64_t(v.index) == a.variant) chosen.push_back(&v);
  SweepRunOptions options;
  options.rig = a.run.rig;
  if (a.run.given("--seconds")) options.seconds = a.run.seconds;
  if (a.run.given("--devices")) options.devices = a.run.devices;
  if (a.run.given("--format")) {
    std::stringstream list(a.run.formats);
    for (std::string f; std::getline(list, f, ',');) {
      if (f != "files" && f != "mcap") cli::usage_error("sensorcl", "--format: unknown format \"" + f + "\" (mcap, files)");
      options.formats.push_back(f);
    }
  }
  std::vector<std::filesystem::path> folders;
  try {
    std::filesystem::create_directories(dir);
    write_variant_list(dir, variants);
    for (const SweepVariant* v : chosen) folders.push_back(write_sweep_variant(a.run.scenario, options, *v, dir));
  } catch (const Error& e) {
    cli::usage_error("sensorcl", e.what());
  } catch (const std::filesystem::filesystem_error& e) {
    cli::usage_error("sensorcl", e.what());
  }
  // Up to --jobs runs at once; each reports when it ends.
  int failed = 0;
  std::vector<std::pair<pid_t, size_t>> running;
  size_t next = 0;
  while (next < chosen.size() || !running.empty()) {
    while (next < chosen.size() && running.size() < a.jobs) {
      try {
        running.emplace_back(spawn_run(a, folders[next]), next);
      } catch (const Error& e) {
        std::fprintf(stderr, "sensorcl: %s\n", e.what());
        ++failed;
      }
      ++next;
    }
    if (running.empty()) continue;
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) break;
    for (size_t i = 0; i < running.size(); ++i) {
      if (running[i].first != pid) continue;
      const SweepVariant& v = *chosen[running[i].second];
      const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      failed += !ok;
      std::printf("%s: %s\n", describe(v).c_str(),
                  ok ? "done" : WIFEXITED(status) ? ("failed, exit " + std::to_string(WEXITSTATUS(status))).c_str()
                                                  : "failed, killed");
      std::fflush(stdout);
      running.erase(running.begin() + long(i));
      break;
    }
  }
  std::printf("sweep: %zu of %zu variants done in %s\n", chosen.size() - size_t(failed), chosen.size(),
              dir.string().c_str());
  return failed ? 1 : 0;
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
#ifdef SENSORCL_HAVE_MPI
  cli::add_number(*run_cmd, "--rank-timeout", "S",
                  "under mpirun: a rank silent this long fails the run (default 30; heartbeats are 1 s apart)",
                  &run.rank_timeout, cli::Range{2.0, 3600.0});
#endif

  SweepArgs sweep;
  CLI::App* sweep_cmd =
      app.add_subcommand("sweep", "run variants of a scenario (seeds x --set alternatives), one folder and process each");
  cli::apply_style(*sweep_cmd);
  sweep.run.command = sweep_cmd;
  sweep_cmd->add_option("SCENARIO", sweep.run.scenario, "the scenario file (JSON)")->required();
  sweep_cmd->add_option("--out", sweep.run.out, "output folder: DIR/variant-NNNN per variant")
      ->type_name("DIR")
      ->required();
  sweep_cmd->add_option("--seeds", sweep.seeds, "seeds A..B (inclusive), or one seed")->type_name("A..B")->required();
  sweep_cmd->add_option("--set", sweep.settings, "KEY=VALUE[|VALUE...]: a dotted JSON key and its alternatives")
      ->type_name("KEY=V");
  cli::add_number(*sweep_cmd, "--variant", "K", "write and run variant K only (a job array's task id)",
                  &sweep.variant, cli::Range<int64_t>{0, 999999999});
  cli::add_number(*sweep_cmd, "--jobs", "J", "runs at once (default 1)", &sweep.jobs, cli::Range{1u, 1024u});
  sweep_cmd->add_flag("--list", sweep.list, "print the variants and run nothing");
  cli::add_number(*sweep_cmd, "--seconds", "S", "simulated seconds of each run", &sweep.run.seconds,
                  cli::Range{1e-9, 1e7});
  cli::add_number(*sweep_cmd, "--devices", "N", "each run uses the first N OpenCL devices", &sweep.run.devices,
                  cli::Range{0u, 1024u});
  sweep_cmd->add_option("--format", sweep.run.formats, "what each run writes: mcap, files or mcap,files")
      ->type_name("LIST");
  sweep_cmd->add_option("--rig", sweep.run.rig, "a rig file that replaces the scenario's rig")->type_name("FILE");
  sweep_cmd->add_flag("--progress", sweep.run.progress, "each run reports progress on stderr");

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
  if (sweep_cmd->parsed()) return sweep_command(sweep);
  if (validate_cmd->parsed()) return validate_command(validate_files);
  return presets_command(preset);
}
