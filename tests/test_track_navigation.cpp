// samples/track_navigation closes the loop: lidar frames steer the car that
// carries the lidar round a track it has never seen. One lap of one track
// (seed 1) must complete without touching a cone, and the run must leave its
// outputs; this checks the loop, not its speed.
#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "tests/process.hpp"

namespace fs = std::filesystem;
using sensorcl::test::quote;
using sensorcl::test::tool;

TEST_CASE("track navigation: one lap of an unseen track, lidar only, no cone touched") {
  sensorcl::test::TempDir dir;
  const auto r = sensorcl::test::run_process(dir, quote(tool("track_navigation")) + " --out run --seed 1");
  CAPTURE(r.err);
  CHECK(r.code == 0);
  REQUIRE(r.out.rfind("lap 1 seed 1 completed yes min_clearance_m ", 0) == 0);
  CHECK(r.out.find(" cones_hit 0 ") != std::string::npos);
  // The least clearance cannot beat the track's geometry: half of 2 m, less
  // half the car's 0.3 m width and a cone's 0.1 m radius.
  const double clearance = std::stod(r.out.substr(r.out.find("min_clearance_m ") + 16));
  CHECK(clearance > 0.1);
  CHECK(clearance <= 0.75 + 1e-9);
  for (const char* f : {"run/track.csv", "run/track.gp", "run/run.mcap", "run/clouds/000000.png",
                        "run/first_person/000000.png", "run/chase/000000.png"})
    CHECK_MESSAGE(fs::exists(dir / f), f);

  const auto bad = sensorcl::test::run_process(dir, quote(tool("track_navigation")) + " --lidar-samples 4");
  CHECK(bad.code == 2);
  CHECK(bad.err.find("--lidar-samples") != std::string::npos);
}
