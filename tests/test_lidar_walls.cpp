// samples/lidar_walls: the report's Figure 4.5 experiment as the sample runs
// it (one manager per sample count, the near wall moving under the beam).
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <sys/wait.h>

#include "tests/support.hpp"

namespace {

int exit_code(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Row {
  double offset;
  int samples;
  double range, intensity;
};

}  // namespace

TEST_CASE("samples: lidar_walls reproduces report Figure 4.5 (1, 9, 81 samples, strongest return)") {
  sensorcl::test::TempDir dir("lidar_walls");
  const std::string bin = std::string(SENSORCL_BIN_DIR) + "/lidar_walls";
  const auto out = dir / "out";
  REQUIRE(exit_code(bin + " --out '" + out.string() + "' > '" + (dir / "log.txt").string() + "' 2>&1") == 0);

  std::ifstream in(out / "lidar_walls.csv");
  REQUIRE(in);
  std::string line;
  std::getline(in, line);
  CHECK(line == "offset_m,samples,range_m,intensity");
  std::map<int, std::vector<Row>> by_samples;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::vector<double> cells;
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(std::stod(cell));
    REQUIRE(cells.size() == 4);
    by_samples[int(cells[1])].push_back({cells[0], int(cells[1]), cells[2], cells[3]});
  }
  REQUIRE(by_samples.size() == 3);
  std::map<int, double> switches;
  for (const auto& entry : by_samples) {
    const int samples = entry.first;  // clang before 16 cannot CAPTURE a structured binding
    const std::vector<Row>& rows = entry.second;
    CAPTURE(samples);
    REQUIRE(rows.size() == 97);  // -0.12 .. +0.12 m in steps of 0.0025 m
    double min_intensity = INFINITY, switch_at = NAN;
    int switch_count = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
      CAPTURE(rows[i].offset);
      CHECK(rows[i].offset == doctest::Approx(-0.12 + 0.0025 * double(i)));
      CHECK((std::abs(rows[i].range - 50) < 0.01 || std::abs(rows[i].range - 60) < 0.01));
      CHECK(rows[i].intensity > 0.0);
      CHECK(rows[i].intensity <= 1.0 + 1e-4);
      min_intensity = std::min(min_intensity, rows[i].intensity);
      if (i > 0 && (rows[i - 1].range < 55) != (rows[i].range < 55)) {
        ++switch_count;
        if (rows[i].range > 55) switch_at = rows[i].offset;
      }
    }
    // Far from the edge the beam sees one wall whole.
    CHECK(rows.front().range == doctest::Approx(50).epsilon(1e-4));
    CHECK(rows.front().intensity == doctest::Approx(1.0).epsilon(1e-4));
    CHECK(rows.back().range == doctest::Approx(60).epsilon(1e-4));
    CHECK(rows.back().intensity == doctest::Approx(1.0).epsilon(1e-4));
    CHECK(switch_count == 1);  // one switch, 50 -> 60 m
    const double expected = samples == 1 ? 1.0 : samples == 9 ? 2.0 / 3.0 : 5.0 / 9.0;
    CHECK(std::abs(min_intensity - expected) < 1e-3);
    // The edge crosses the beam axis near offset 0.
    CHECK(std::abs(switch_at) < 0.0025 + 1e-9);
    switches[samples] = switch_at;
  }
  REQUIRE(switches.count(1) == 1);
  REQUIRE(switches.count(9) == 1);
  REQUIRE(switches.count(81) == 1);
  CHECK(switches[1] == switches[9]);  // the same offset for all three
  CHECK(switches[9] == switches[81]);

  CHECK(std::filesystem::exists(out / "lidar_walls.gp"));
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    std::ifstream png(out / "lidar_walls.png", std::ios::binary);
    REQUIRE(png);
    char sig[8] = {};
    png.read(sig, 8);
    CHECK(std::string(sig, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  }

  CHECK(exit_code(bin + " --help > /dev/null 2>&1") == 0);
  CHECK(exit_code(bin + " --bogus > /dev/null 2>&1") == 2);
  CHECK(exit_code(bin + " --out > /dev/null 2>&1") == 2);  // --out without its value
}
