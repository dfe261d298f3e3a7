// `sensorcl sweep` as a user runs it: four seeds, four folders, each rerun
// from its own scenario.json byte for byte; --set alternatives crossed with
// the seeds; file names rebased; job-array selection and usage errors.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/sensors/scenario/scenario_sweep.hpp"
#include "sensorcl/version.hpp"
#include "tests/process.hpp"

namespace fs = std::filesystem;
using sensorcl::test::quote;
using sensorcl::test::slurp;
using sensorcl::test::tool;
using TempDir = sensorcl::test::TempDir;

namespace {

void spit(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

// A noisy lidar and an IMU around a mesh loaded from a sibling folder, so
// both randomness and a relative file name are in play.
void write_scenario(const fs::path& dir) {
  spit(dir / "meshes/wall.obj", "v 0 -20 -5\nv 0 20 -5\nv 0 20 5\nv 0 -20 5\nf 1 2 3 4\n");
  spit(dir / "scenarios/small.json", R"({"sensorcl": 1,
    "scene": {"objects": [{"mesh": {"file": "../meshes/wall.obj"}, "pose": {"xyz_m": [12, 0, 0]}},
                          {"plane": {"size_m": [100, 100]}}]},
    "bodies": [{"name": "car", "type": "vehicle", "pose": {"xyz_m": [0, 0, 0.5]}, "inputs": {"speed_mps": 3}}],
    "rig": {"sensors": [
      {"name": "lidar", "type": "lidar", "mount": {"body": "car", "xyz_m": [0, 0, 1]}, "timing": {"rate_hz": 10},
       "params": {"columns": 180, "channels": 4}, "noise": {"range_m": 0.05}},
      {"name": "imu", "type": "imu", "mount": {"body": "car"}, "timing": {"rate_hz": 100},
       "noise": {"accel_mps2": {"white_stddev": [0.1, 0.1, 0.1]}}}]},
    "run": {"duration_s": 5, "out": "elsewhere", "seed": 99}})");
}

// Every output file of a run folder but its plan and summary (timings).
std::set<std::string> outputs(const fs::path& dir) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = fs::relative(e.path(), dir).generic_string();
    if (e.is_regular_file() && name != "plan.txt" && name != "run.txt" && name != "scenario.json" &&
        name != "variant.json")
      files.insert(name);
  }
  return files;
}

}  // namespace

TEST_CASE("sweep: the library names the git commit it was built from") {
  // This checkout is a git repository, so the commit is known (only a build
  // outside git says "unknown"): 40 hex digits, "-dirty" with local changes.
  const std::string commit = sensorcl::source_commit();
  CAPTURE(commit);
  if (!fs::exists(fs::path(SENSORCL_SOURCE_DIR) / ".git")) return;
  const std::string head = commit.substr(0, commit.find('-'));
  CHECK(head.size() == 40);
  CHECK(head.find_first_not_of("0123456789abcdef") == std::string::npos);
  CHECK((commit.size() == 40 || commit.substr(40) == "-dirty"));
}

TEST_CASE("sweep: four seeds give four folders, and each reruns byte for byte from its own scenario.json") {
  TempDir dir;
  write_scenario(dir.path);
  const std::string sensorcl = quote(tool("sensorcl"));
  const auto r = sensorcl::test::run_process(
      dir, sensorcl + " sweep scenarios/small.json --seeds 3..6 --seconds 0.3 --out sweep --jobs 2 --format files,mcap");
  CAPTURE(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("sweep: 4 of 4 variants done") != std::string::npos);
  const std::string listing = slurp(dir / "sweep/variants.csv");
  CHECK(listing == "index,folder,seed,settings\n0,variant-0000,3,\"\"\n1,variant-0001,4,\"\"\n"
                   "2,variant-0002,5,\"\"\n3,variant-0003,6,\"\"\n");
  std::set<std::string> lidar_files;
  for (int i = 0; i < 4; ++i) {
    const fs::path folder = dir / "sweep" / ("variant-000" + std::to_string(i));
    CAPTURE(folder);
    const std::string scenario = slurp(folder / "scenario.json");
    CHECK(scenario.find("\"seed\": " + std::to_string(3 + i)) != std::string::npos);
    CHECK(scenario.find("\"duration_s\": 0.3") != std::string::npos);
    CHECK(scenario.find("\"file\": \"../../meshes/wall.obj\"") != std::string::npos);  // rebased
    CHECK(scenario.find("elsewhere") == std::string::npos);                           // the folder is the output
    CHECK(slurp(folder / "variant.json").find("\"sensorcl_version\"") != std::string::npos);
    CHECK(slurp(folder / "variant.json").find("\"sensorcl_commit\": \"" + std::string(sensorcl::source_commit()) + "\"") !=
          std::string::npos);
    const std::set<std::string> files = outputs(folder);
    REQUIRE(files.count("run.mcap") == 1);
    REQUIRE(files.count("imu.csv") == 1);
    REQUIRE(files.count("lidar/000002.pcd") == 1);
    // The rerun the folder records, into another folder.
    const fs::path again = dir / ("again" + std::to_string(i));
    const auto rerun = sensorcl::test::run_process(
        dir, "cd " + quote(folder) + " && " + sensorcl + " run scenario.json --out " + quote(again));
    CAPTURE(rerun.err);
    REQUIRE(rerun.code == 0);
    CHECK(outputs(again) == files);
    for (const std::string& f : files) {
      CAPTURE(f);
      CHECK(slurp(again / f) == slurp(folder / f));
    }
    lidar_files.insert(slurp(folder / "lidar/000002.pcd"));
  }
  CHECK(lidar_files.size() == 4);  // the seeds differ, so does the noise
}

TEST_CASE("sweep: --set alternatives cross the seeds; --variant runs one; --list runs none; bad input exits 2") {
  TempDir dir;
  write_scenario(dir.path);
  const std::string sweep = quote(tool("sensorcl")) + " sweep scenarios/small.json ";
  const auto list = sensorcl::test::run_process(
      dir, sweep + "--seeds 1..2 --set 'rig.sensors.0.params.columns=90|360' --set scene.atmosphere.fog_mor_m=80 "
                   "--out s --list");
  REQUIRE(list.code == 0);
  CHECK(list.out ==
        "variant-0000 seed 1 rig.sensors.0.params.columns=90 scene.atmosphere.fog_mor_m=80\n"
        "variant-0001 seed 1 rig.sensors.0.params.columns=360 scene.atmosphere.fog_mor_m=80\n"
        "variant-0002 seed 2 rig.sensors.0.params.columns=90 scene.atmosphere.fog_mor_m=80\n"
        "variant-0003 seed 2 rig.sensors.0.params.columns=360 scene.atmosphere.fog_mor_m=80\n");
  CHECK(!fs::exists(dir / "s"));

  // A job-array task: variant 3 only.
  const auto one = sensorcl::test::run_process(
      dir, sweep + "--seeds 1..2 --set 'rig.sensors.0.params.columns=90|360' --set scene.atmosphere.fog_mor_m=80 "
                   "--seconds 0.2 --out s --variant 3 --format files");
  CAPTURE(one.err);
  REQUIRE(one.code == 0);
  CHECK(fs::exists(dir / "s/variant-0003/lidar/000001.pcd"));
  CHECK(!fs::exists(dir / "s/variant-0000"));
  const std::string scenario = slurp(dir / "s/variant-0003/scenario.json");
  CHECK(scenario.find("\"columns\": 360") != std::string::npos);
  CHECK(scenario.find("\"fog_mor_m\": 80") != std::string::npos);

  struct Case {
    std::string args, says;
  };
  const std::vector<Case> bad = {
      {"--seeds 5..3 --out s", "--seeds"},
      {"--seeds 1..x --out s", "--seeds"},
      {"--seeds 1..2 --out s --variant 2", "--variant 2"},
      {"--seeds 1 --out s --set columns", "--set"},
      {"--seeds 1 --out s --set 'rig.sensors.7.params.columns=1'", "not an index"},
      {"--seeds 1 --out s --set 'run.duration_s.x=1'", "goes through a"},
      {"--seeds 1", "--out"},
  };
  for (const Case& c : bad) {
    CAPTURE(c.args);
    const auto r = sensorcl::test::run_process(dir, sweep + c.args);
    CHECK(r.code == 2);
    CHECK(r.err.find(c.says) != std::string::npos);
    CHECK(r.err.find('\n') == r.err.size() - 1);
  }
  // A variant whose run fails (a bad value for the scenario's reader) fails the sweep, naming its file.
  const auto failing = sensorcl::test::run_process(
      dir, sweep + "--seeds 1 --set rig.sensors.0.params.columns=-4 --seconds 0.1 --out f");
  CHECK(failing.code == 1);
  CHECK(failing.out.find("variant-0000 seed 1 rig.sensors.0.params.columns=-4: failed, exit 2") != std::string::npos);
  CHECK(failing.err.find("variant-0000/scenario.json") != std::string::npos);
}

TEST_CASE("sweep: variants are seeds outermost, the last setting fastest") {
  const auto v = sensorcl::sweep_variants(7, 8, {sensorcl::parse_sweep_setting("a=1|2|3"),
                                                 sensorcl::parse_sweep_setting("b=x|y")});
  REQUIRE(v.size() == 12);
  CHECK(v[0].seed == 7);
  CHECK(v[0].settings[0].second == "1");
  CHECK(v[0].settings[1].second == "x");
  CHECK(v[1].settings[1].second == "y");
  CHECK(v[2].settings[0].second == "2");
  CHECK(v[6].seed == 8);
  CHECK(v[11].folder() == "variant-0011");
  CHECK(sensorcl::parse_seed_range("4") == std::pair<uint64_t, uint64_t>{4, 4});
  CHECK_THROWS_AS(sensorcl::parse_sweep_setting("a=1||2"), sensorcl::Error);
}
