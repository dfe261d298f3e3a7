// The custom-sensor sample: a lockstep sensor, a host filter and a device
// filter with its own kernel, all plugged in from outside the library.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "sensorcl/scene/mesh_io.hpp"
#include "sensorcl/scene/procedural.hpp"

namespace {
std::vector<std::vector<double>> read_csv(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);  // header
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}
}  // namespace

TEST_CASE("samples: custom_sensor runs a user's lockstep sensor, host filter and device kernel") {
  const auto dir = std::filesystem::temp_directory_path() / "sensorcl_custom_sensor_test";
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(SENSORCL_BIN_DIR) + "/custom_sensor --seconds 2 --out " + dir.string() + " > /dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
  const auto speed = read_csv(dir / "speed.csv");
  REQUIRE(speed.size() == 20);  // frames k = 0..19 end by t = 2 s at 10 Hz
  double sum = 0, sum2 = 0;
  for (size_t k = 0; k < speed.size(); ++k) {
    CHECK(speed[k][0] == doctest::Approx(0.1 * k));
    CHECK(speed[k][2] == doctest::Approx(6.0));
    const double e = speed[k][3] - speed[k][2];
    CHECK(e != 0.0);
    sum += e;
    sum2 += e * e;
  }
  const double sd = std::sqrt(sum2 / speed.size());
  CHECK(sd > 0.02);  // sigma 0.05 over 20 draws
  CHECK(sd < 0.09);
  CHECK(std::abs(sum / speed.size()) < 0.05);
  const auto ranges = read_csv(dir / "range_clamped.csv");
  REQUIRE(ranges.size() == 21);
  for (const auto& r : ranges) {
    CHECK(r[1] > 0.0);  // the car drives close by trees
    CHECK(r[2] <= 30.0);  // the device filter clamped every pixel, sky included
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("samples: reference_scene writes the benchmark scene as a PLY that loads back whole") {
  const auto dir = std::filesystem::temp_directory_path() / "sensorcl_reference_scene_test";
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(SENSORCL_BIN_DIR) + "/reference_scene --seed 2 --out " + dir.string() + " > /dev/null";
  REQUIRE(std::system(cmd.c_str()) == 0);
  sensorcl::Scene scene;
  const auto info = sensorcl::build_reference_scene(scene, 2);
  const sensorcl::Mesh loaded = sensorcl::load_mesh(dir / "reference_scene.ply");
  CHECK(loaded.triangle_count() == info.terrain_triangles + info.tree_triangles);
  CHECK(loaded.triangle_count() > 165000);
  const sensorcl::Mesh flat = scene.flatten();
  REQUIRE(loaded.vertex_count() == flat.vertex_count());
  for (size_t i = 0; i < flat.vertex_count(); i += 997) CHECK(loaded.positions[i] == flat.positions[i]);
  CHECK(std::system((std::string(SENSORCL_BIN_DIR) + "/reference_scene --bogus 2> /dev/null").c_str()) != 0);
  std::filesystem::remove_all(dir);
}
