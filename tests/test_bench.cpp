// The benchmark runner (build/bin/sensorcl-bench) as CI and users run it:
// every study's --quick configuration produces <study>.csv with the runner's
// common columns, a non-empty <study>.png and <study>.md, and exits 0; usage
// errors exit 2 with one line. ctest label bench-smoke.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/process.hpp"

namespace fs = std::filesystem;
using namespace sensorcl::test;

namespace {

std::string bench() { return quote(tool("sensorcl-bench")); }

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cur;
  for (char c : line) {
    if (c == ',') cells.push_back(cur), cur.clear();
    else cur += c;
  }
  cells.push_back(cur);
  return cells;
}

void check_study_outputs(const fs::path& dir, const std::string& study) {
  const auto csv = lines_of(slurp(dir / (study + ".csv")));
  REQUIRE_MESSAGE(csv.size() >= 2, study << ".csv has no rows");
  const auto header = split_csv(csv[0]);
  const std::vector<std::string> common{"sim_seconds", "wall_seconds", "wall_per_sim_second", "rays_per_second",
                                        "devices"};
  REQUIRE(header.size() > common.size());
  CHECK(std::equal(common.begin(), common.end(), header.end() - long(common.size())));
  const size_t wall = header.size() - 4, devices = header.size() - 1;
  for (size_t i = 1; i < csv.size(); ++i) {
    const auto row = split_csv(csv[i]);
    REQUIRE_MESSAGE(row.size() == header.size(), study << ".csv row " << i << ": " << csv[i]);
    CHECK(std::stod(row[wall]) > 0);
    CHECK(std::stoi(row[devices]) >= 1);
  }
  std::error_code ec;
  CHECK_MESSAGE(fs::file_size(dir / (study + ".png"), ec) > 1000, study << ".png missing or empty");
  const std::string md = slurp(dir / (study + ".md"));
  CHECK(md.find("# " + study) == 0);
}

}  // namespace

TEST_CASE("bench: every study's quick run writes its CSV, plot and summary") {
  TempDir dir("bench");
  const auto list = run_process(dir, bench() + " --list");
  REQUIRE(list.code == 0);
  const auto studies = lines_of(list.out);
  REQUIRE(studies.size() >= 4);
  for (const std::string& study : studies) {
    SUBCASE(study.c_str()) {
      const auto r = run_process(dir, bench() + " " + quote(study) + " --quick --out out");
      INFO(study << " stderr: " << r.err);
      REQUIRE(r.code == 0);
      check_study_outputs(dir.path / "out", study);
    }
  }
}

TEST_CASE("bench: usage errors exit 2 with a one-line reason") {
  TempDir dir("bench-usage");
  for (const std::string args : {"no-such-study", "lidar --sim-seconds 0", "lidar --sim-seconds -1",
                                  "lidar --max-count 0", "lidar --max-pixels 0", "lidar --bogus", "",
                                  "lidar --device-kind foo", "lidar --seed -1", "lidar --sim-seconds nan"}) {
    const auto r = run_process(dir, bench() + " " + args + " --out out");
    INFO("args: " << args << " stderr: " << r.err);
    CHECK(r.code == 2);
    CHECK(lines_of(r.err).size() == 1);
    CHECK(r.err.rfind("sensorcl-bench: ", 0) == 0);
  }
  CHECK(run_process(dir, bench() + " --help").code == 0);
}

TEST_CASE("bench: the lockstep study runs --sim-seconds, not its own default") {
  TempDir dir("bench-lockstep");
  const auto r = run_process(dir, bench() + " lockstep --quick --sim-seconds 0.05 --out out");
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto csv = lines_of(slurp(dir.path / "out/lockstep.csv"));
  REQUIRE(csv.size() >= 2);
  const auto header = split_csv(csv[0]);
  const size_t sim = size_t(std::find(header.begin(), header.end(), "sim_seconds") - header.begin());
  REQUIRE(sim < header.size());
  for (size_t i = 1; i < csv.size(); ++i) {
    CAPTURE(csv[i]);
    CHECK(std::stod(split_csv(csv[i])[sim]) == doctest::Approx(0.05).epsilon(1e-6));
  }
}
