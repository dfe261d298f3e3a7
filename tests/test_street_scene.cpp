// samples/street_scene: the report's street demonstration. The generator is
// deterministic (scenarios/street.json and its assets are seed 1's output,
// byte for byte; the textures pixel for pixel), and a short run must show every class it placed in the
// cameras' segmentation and every pedestrian moving in the lidar, at the
// speed it walks.
#include <doctest/doctest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "sensorcl/engine/base/image_io.hpp"
#include "tests/process.hpp"

namespace fs = std::filesystem;
using sensorcl::test::quote;
using sensorcl::test::tool;

namespace {
std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

TEST_CASE("street scene: scenarios/street.json is the generator's seed 1, byte for byte") {
  sensorcl::test::TempDir dir;
  const auto r = sensorcl::test::run_process(dir, quote(tool("street_scene")) + " --scenario-only --out gen --seed 1");
  CAPTURE(r.err);
  REQUIRE(r.code == 0);
  const fs::path root = fs::path(SENSORCL_SOURCE_DIR) / "scenarios";
  CHECK(bytes(dir / "gen/street.json") == bytes(root / "street.json"));
  size_t assets = 0;
  for (const auto& e : fs::directory_iterator(dir / "gen/street")) {
    CAPTURE(e.path().filename());
    if (e.path().extension() == ".png") {  // pixels: zlib builds differ in their bytes
      const sensorcl::Channel made = sensorcl::read_png(e.path()), kept = sensorcl::read_png(root / "street" / e.path().filename());
      CHECK(made.width == kept.width);
      CHECK(made.height == kept.height);
      CHECK(std::ranges::equal(made.values<uint8_t>(), kept.values<uint8_t>()));
    } else {
      CHECK(bytes(e.path()) == bytes(root / "street" / e.path().filename()));
    }
    ++assets;
  }
  size_t checked_in = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(root / "street")) ++checked_in;
  CHECK(assets == checked_in);
  CHECK(assets > 10);  // the road, the textures, the material library, the buildings
  // Another seed gives another street.
  const auto other = sensorcl::test::run_process(dir, quote(tool("street_scene")) + " --scenario-only --out other --seed 2");
  REQUIRE(other.code == 0);
  CHECK(bytes(dir / "other/street.json") != bytes(root / "street.json"));
}

TEST_CASE("street scene: the segmentation shows every class placed and the lidar sees the pedestrians walk") {
  sensorcl::test::TempDir dir;
  const auto r = sensorcl::test::run_process(dir, quote(tool("street_scene")) + " --out run --seed 1 --seconds 1.5");
  CAPTURE(r.out);
  CAPTURE(r.err);
  CHECK(r.code == 0);
  CHECK(r.out.find("classes placed: 12 ") != std::string::npos);
  CHECK(r.out.find("classes the cameras saw: 12 (all)") != std::string::npos);
  size_t walkers = 0;
  for (size_t at = r.out.find("seen moving"); at != std::string::npos; at = r.out.find("seen moving", at + 1)) ++walkers;
  CHECK(walkers == 5);  // four on the sidewalks, one crossing
  CHECK(r.out.find("NOT seen moving") == std::string::npos);
  CHECK(r.out.find("real-time factor ") != std::string::npos);
  for (const char* f : {"run/street.json", "run/manifest.csv", "run/run.mcap", "run/plan.txt", "run/camera_front/000000.png",
                        "run/lidar_long/000000.pcd", "run/segmentation/000000.png", "run/segmentation.csv",
                        "run/clouds/intensity_000000.png", "run/clouds/height_000000.png", "run/pedestrians.csv",
                        "run/summary.txt"})
    CHECK_MESSAGE(fs::exists(dir / f), f);

  const auto bad = sensorcl::test::run_process(dir, quote(tool("street_scene")) + " --seconds 0");
  CHECK(bad.code == 2);
  CHECK(bad.err.find("--seconds") != std::string::npos);
}
