// The `ranks` study: `mpirun -np K sensorcl run` (the MPI mode,
// sensors/scenario/cli/mpi_ranks.hpp) on a lidar-heavy scenario for K = 1 ..
// N ranks, each bound to one core (--bind-to core) with one PoCL thread,
// rounds interleaved so that the speed-up over one rank is a ratio measured
// side by side. Two output settings: "files" (rank 0 writes every PCD, as
// `sensorcl run` does) and "none" (frames are delivered and dropped), which
// separates what the ranks share from what rank 0 alone does. From each
// run's "mpi:" line: the bytes rank 0 sends per scene update (the state
// packets) and receives per remote frame.
//
// The scenario: four HDL-32E lidars (9 samples per beam, 10 Hz) on the
// quick-start car in the reference scene, and a van that drives across, so
// every frame needs new scene snapshots. N = the machine's cores (at most 4,
// --max-count caps it). Without mpirun (or a sensorcl built without MPI)
// only the one-process row is measured, and the summary says why.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <regex>
#include <string>
#include <vector>

#include <unistd.h>

#include "bench/child_process.hpp"
#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/base/error.hpp"

namespace sensorcl::bench {
namespace {

constexpr const char* kScenario = R"({
  "sensorcl": 1,
  "description": "sensorcl-bench ranks: four HDL-32E lidars (9 samples per beam) on the quick-start car, a van driving across",
  "scene": {"reference": {"seed": 1},
            "objects": [{"name": "van", "box": {"size_m": [4.5, 1.9, 2.2]}, "body": "van", "pose": {"xyz_m": [0, 0, 1.1]}}]},
  "bodies": [
    {"name": "car", "type": "vehicle", "wheelbase_m": 2.7,
     "pose": {"xy_m": [-23.0969883, 9.5670858], "z_above_ground_m": 0.5, "rpy_deg": [0, 0, 247.5]},
     "inputs": {"speed_mps": 8.0, "steering_deg": 6.16405244}},
    {"name": "van", "type": "actor", "pose": {"xy_m": [-15, -5], "z_above_ground_m": 0}, "velocity_mps": [0, 5, 0]}
  ],
  "rig": {"sensors": [
    {"name": "lidar_0", "preset": "HDL-32E", "mount": {"body": "car", "xyz_m": [1, 0, 1.9]}, "params": {"sample_radius": 2}},
    {"name": "lidar_1", "preset": "HDL-32E", "mount": {"body": "car", "xyz_m": [0, 1, 1.9], "rpy_deg": [0, 0, 90]}, "params": {"sample_radius": 2}},
    {"name": "lidar_2", "preset": "HDL-32E", "mount": {"body": "car", "xyz_m": [-1, 0, 1.9], "rpy_deg": [0, 0, 180]}, "params": {"sample_radius": 2}},
    {"name": "lidar_3", "preset": "HDL-32E", "mount": {"body": "car", "xyz_m": [0, -1, 1.9], "rpy_deg": [0, 0, 270]}, "params": {"sample_radius": 2}}
  ]},
  "run": {"duration_s": 2.0, "step_s": 0.01, "seed": 1, "out": "out/ranks", "formats": ["files"]}
})";

struct RunResult {
  double wall = INFINITY;  // of the stepping loop: simulated / real-time factor
  double frames = 0, update_bytes = 0, frame_bytes = 0, scene_updates = 0;
  double rays_per_sim_second = 0;
};

std::string shell_quote(const std::string& s) {
  std::string q(1, '\'');
  for (char c : s) q.append(c == '\'' ? std::string("'\\''") : std::string(1, c));
  q.push_back('\'');
  return q;
}

// Runs a command line; its stdout and stderr together, and its exit status.
std::pair<std::string, int> run_shell(const std::string& command) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) throw Error("cannot start a shell", "ranks");
  std::string text;
  char buf[4096];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) text.append(buf, n);
  const int status = ::pclose(pipe);
  return {text, status};
}

double number_after(const std::string& text, const std::string& pattern, const std::string& where) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) throw Error("no match for /" + pattern + "/ in:\n" + text, where);
  return std::stod(m[1].str());
}

// mpirun is on PATH and this sensorcl has the MPI mode (only it takes --rank-timeout).
bool mpirun_works(const std::string& sensorcl) {
  return run_shell("command -v mpirun >/dev/null && " + sensorcl + " run --help | grep -q -- --rank-timeout").second == 0;
}

// Rays per simulated second over all devices, from the run's plan.
double planned_rays(const std::string& text) {
  double mrays = 0;
  const std::regex device(R"(device [0-9]+: ([0-9.eE+-]+) Mrays/s simulated)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), device); it != std::sregex_iterator(); ++it)
    mrays += std::stod((*it)[1].str());
  return mrays * 1e6;
}

RunResult run_ranks(const std::string& sensorcl, const std::string& scenario, const std::string& out, int ranks,
                    bool files, double sim, bool with_mpirun) {
  // Under AddressSanitizer (scripts/sanitize.sh runs this study's quick run)
  // Open MPI's unloaded plugins leave leaks LeakSanitizer cannot name, as in
  // tests/mpi_test.sh: leak checks off for these runs only.
  std::string env = "env POCL_DEVICES=pthread POCL_MAX_PTHREAD_COUNT=1 POCL_CPU_MAX_CU_NUM=1 "
                    "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ";
  if (const char* asan = std::getenv("ASAN_OPTIONS")) env += "ASAN_OPTIONS=" + shell_quote(std::string(asan) + ":detect_leaks=0") + " ";
  std::string launcher;
  if (with_mpirun) {
    launcher = "mpirun -np " + std::to_string(ranks) + " --bind-to core --map-by core";
    if (ranks > int(hardware_threads())) launcher += " --oversubscribe";
  }
  const std::string command = env + launcher + " " + sensorcl + " run " + shell_quote(scenario) + " --seconds " +
                              fixed(sim, 3) + " --out " + shell_quote(out) + " --no-progress --format " +
                              (files ? "files" : "''");
  const auto [text, status] = run_shell(command);
  const std::string where = "ranks: " + std::to_string(ranks) + " rank(s)";
  if (status != 0) throw Error("the run failed (" + command + "):\n" + text, where);
  RunResult r;
  r.wall = sim / number_after(text, R"(real-time factor ([0-9.eE+-]+))", where);
  r.rays_per_sim_second = planned_rays(text);
  if (ranks > 1) {
    r.scene_updates = number_after(text, R"(to ranks: ([0-9]+) scene updates)", where);
    r.update_bytes = number_after(text, R"(scene updates \(([0-9]+) bytes)", where);
    r.frames = number_after(text, R"(from ranks: ([0-9]+) frames)", where);
    r.frame_bytes = number_after(text, R"(frames \(([0-9]+) bytes\))", where);
  }
  return r;
}

}  // namespace

int run_ranks(const StudyOptions& opt) {
  char self[4096] = {};
  const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) throw Error("cannot find this program's folder", "ranks");
  const std::string sensorcl = (std::filesystem::path(std::string(self, size_t(n))).parent_path() / "sensorcl").string();
  std::filesystem::create_directories(opt.out);
  const std::string scenario = (opt.out / "ranks-scenario.json").string();
  std::ofstream(scenario) << kScenario;
  const bool mpi = mpirun_works(sensorcl);
  int max_ranks = mpi ? int(std::min(4u, hardware_threads())) : 1;
  if (opt.max_count > 0) max_ranks = std::min<int>(max_ranks, int(opt.max_count));
  max_ranks = std::max(max_ranks, 1);
  const double sim = opt.sim(2.0, 0.3);
  const int rounds = opt.quick ? 1 : 3;
  const std::vector<bool> outputs = {true, false};

  // A first run compiles the kernels into PoCL's cache, outside the timing.
  run_ranks(sensorcl, scenario, (opt.out / "ranks-run").string(), 1, false, 0.1, mpi);
  std::vector<std::vector<RunResult>> best(outputs.size(), std::vector<RunResult>(size_t(max_ranks)));
  Progress progress("ranks", size_t(rounds) * outputs.size() * size_t(max_ranks));
  for (int round = 0; round < rounds; ++round)
    for (size_t o = 0; o < outputs.size(); ++o)
      for (int k = 1; k <= max_ranks; ++k) {
        progress.step(std::to_string(k) + " rank(s), outputs " + (outputs[o] ? "files" : "none"));
        const RunResult r = run_ranks(sensorcl, scenario, (opt.out / "ranks-run").string(), k, outputs[o], sim, mpi);
        if (r.wall < best[o][size_t(k - 1)].wall) best[o][size_t(k - 1)] = r;
      }
  std::filesystem::remove_all(opt.out / "ranks-run");

  StudyReport report("ranks", {"outputs", "ranks", "speedup", "scene_updates", "bytes_per_scene_update",
                               "remote_frames", "bytes_per_remote_frame"});
  std::string findings = "Speed-up over one rank (wall time of the stepping loop), best of " + std::to_string(rounds) +
                         " interleaved rounds:\n\n";
  for (size_t o = 0; o < outputs.size(); ++o)
    for (int k = 1; k <= max_ranks; ++k) {
      const RunResult& r = best[o][size_t(k - 1)];
      const double speedup = best[o][0].wall / r.wall;
      const double per_update = r.scene_updates > 0 ? r.update_bytes / r.scene_updates : 0.0;
      const double per_frame = r.frames > 0 ? r.frame_bytes / r.frames : 0.0;
      const char* kind = outputs[o] ? "files" : "none";
      report.add({kind, cell(uint64_t(k)), cell(speedup), cell(r.scene_updates), cell(per_update), cell(r.frames),
                  cell(per_frame)},
                 Measurement{sim, r.wall, r.rays_per_sim_second * sim, size_t(k)});
      std::cout << "ranks " << kind << " " << k << ": " << fixed(r.wall, 3) << " s wall, speed-up "
                << fixed(speedup, 2) << ", " << uint64_t(per_update) << " bytes per scene update, "
                << uint64_t(per_frame) << " bytes per remote frame\n";
      if (k == 1) continue;
      const std::string line = std::string("ratio ranks-") + kind + "-" + std::to_string(k) + "-vs-1 " +
                               fixed(speedup, 3);
      std::cout << line << "\n";
      findings += "    " + line + "\n";
    }
  if (!mpi) findings += "\nmpirun was not found (or sensorcl was built without MPI): only one process ran.\n";
  const std::string intro =
      "`mpirun -np K --bind-to core sensorcl run` on four HDL-32E lidars (1800 x 32 beams, 9 samples per beam, "
      "10 Hz) on the quick-start car, with a van driving across the reference scene; one PoCL thread per rank, " +
      fixed(sim, 2) + " simulated s per run" + (opt.quick ? " (quick run)" : "") +
      ". Rank 0 runs the dynamics and the delivery and renders its share; the others render theirs and send the "
      "frames back. Outputs \"files\": rank 0 writes every PCD; \"none\": frames are delivered and dropped.";
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "ranks", .y = "speedup", .series = "outputs",
                                .title = "ranks: speed-up of sensorcl run over one rank, one core per rank",
                                .x_label = "MPI ranks", .y_label = "speed-up"});
  report.write_markdown(opt.out, intro, findings);
  return 0;
}

}  // namespace sensorcl::bench
