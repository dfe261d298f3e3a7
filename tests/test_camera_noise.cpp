// samples/camera_noise: the report's Figure 3.4 check, run as users run it.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The first line of `log` that starts with `prefix`.
bool find_line(const std::string& log, const std::string& prefix, std::string* line) {
  std::istringstream in(log);
  for (std::string l; std::getline(in, l);)
    if (l.rfind(prefix, 0) == 0) return *line = l, true;
  return false;
}

}  // namespace

TEST_CASE("samples: camera_noise fits sigma1, sigma2 of eq. 3.5 and the AWGN sigma within 5% (report Figure 3.4)") {
  sensorcl::test::TempDir dir("camera_noise");
  const std::string bin = std::string(SENSORCL_BIN_DIR) + "/camera_noise";
  const auto out = dir / "out";
  const auto log_path = dir / "log.txt";
  REQUIRE(exit_code(bin + " --out '" + out.string() + "' --seed 3 > '" + log_path.string() + "' 2>&1") == 0);
  const std::string log = slurp(log_path);
  CAPTURE(log);

  std::string line;
  REQUIRE(find_line(log, "sigma1=", &line));
  double s1 = 0, s2 = 0;
  REQUIRE(std::sscanf(line.c_str(), "sigma1=%lf sigma2=%lf", &s1, &s2) == 2);
  CHECK(s1 == doctest::Approx(0.0325).epsilon(0.05));
  CHECK(s2 == doctest::Approx(0.00627).epsilon(0.05));
  REQUIRE(find_line(log, "awgn_sigma=", &line));
  double aw = 0;
  REQUIRE(std::sscanf(line.c_str(), "awgn_sigma=%lf", &aw) == 1);
  CHECK(aw == doctest::Approx(0.0093).epsilon(0.05));

  for (const char* f : {"clean.png", "awgn.png", "pixel_dependent.png", "fit.csv", "fit.gp"}) {
    CAPTURE(f);
    CHECK(std::filesystem::file_size(out / f) > 0);
  }
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) CHECK(std::filesystem::file_size(out / "fit.png") > 0);
  const std::string png = slurp(out / "awgn.png");
  CHECK(png.substr(1, 3) == "PNG");

  std::istringstream csv(slurp(out / "fit.csv"));
  std::getline(csv, line);
  CHECK(line == "intensity,count,variance_pixel_dependent,variance_awgn,fit_variance,model_variance");
  int rows = 0;
  for (; std::getline(csv, line); ++rows) {
    double i, n, vp, va, fit, model;
    REQUIRE(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &i, &n, &vp, &va, &fit, &model) == 6);
    CHECK(i >= 0.0);
    CHECK(i <= 1.0);
    CHECK(n > 1000);
    CHECK(vp == doctest::Approx(model).epsilon(0.05));
    CHECK(va == doctest::Approx(0.0093 * 0.0093).epsilon(0.05));
  }
  CHECK(rows == 32);

  // Same seed: the same noisy bytes; another seed: other bytes.
  const auto again = dir / "again";
  const auto other = dir / "other";
  REQUIRE(exit_code(bin + " --out '" + again.string() + "' --seed 3 --frames 1 > /dev/null 2>&1") == 0);
  REQUIRE(exit_code(bin + " --out '" + other.string() + "' --seed 4 --frames 1 > /dev/null 2>&1") == 0);
  CHECK(slurp(again / "pixel_dependent.png") == slurp(out / "pixel_dependent.png"));
  CHECK(slurp(again / "awgn.png") == png);
  CHECK(slurp(other / "pixel_dependent.png") != slurp(out / "pixel_dependent.png"));

  // Exit codes: --help 0, usage errors 2.
  CHECK(exit_code(bin + " --help > /dev/null 2>&1") == 0);
  CHECK(exit_code(bin + " --bogus > /dev/null 2>&1") == 2);
  CHECK(exit_code(bin + " --seed abc > /dev/null 2>&1") == 2);
  CHECK(exit_code(bin + " --width 1 --out '" + (dir / "x").string() + "' > /dev/null 2>&1") == 2);
  CHECK(exit_code(bin + " --frames 0 --out '" + (dir / "x").string() + "' > /dev/null 2>&1") == 2);
}
