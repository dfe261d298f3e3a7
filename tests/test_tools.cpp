// The command-line tools (build/bin/raycast, build/bin/quickstart) run as a
// user would run them: real processes, real files in a temporary directory,
// exit codes and messages checked.
#include <doctest/doctest.h>

#include "sensorcl/sensors/pointcloud_io.hpp"
#include "tests/process.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sensorcl/engine/frame.hpp"
#include "sensorcl/engine/base/image_io.hpp"

#include <png.h>

namespace fs = std::filesystem;

namespace {

using sensorcl::test::lines_of;
using sensorcl::test::quote;
using sensorcl::test::slurp;
using sensorcl::test::tool;
using TempDir = sensorcl::test::TempDir;
using Run = sensorcl::test::ProcessResult;

void spit(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

Run run(const TempDir& dir, const std::string& args) { return sensorcl::test::run_process(dir, args); }

// The closed cube [-1, 1]^3 as an OBJ with one counter-clockwise quad per
// face. Fan triangulation of quad k (a b c d) gives triangle 2k = (a b c) and
// 2k + 1 = (a c d):
//   0,1  z = -1   0,1: (-1,-1) (-1,1) (1,1) | (-1,-1) (1,1) (1,-1) in (x,y): 0 where y > x, 1 where y < x
//   2,3  z = +1   (x,y) from (-1,-1) via (1,-1): 2 where y < x, 3 where y > x
//   4,5  y = -1   (x,z) from (-1,-1) via (1,-1): 4 where z < x, 5 where z > x
//   6,7  x = +1   (y,z) from (-1,-1) via (1,-1): 6 where z < y, 7 where z > y
//   8,9  y = +1,  10,11  x = -1 (not aimed at)
constexpr const char* kCubeObj =
    "# unit cube, one quad per face\n"
    "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\n"
    "v -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
    "f 1 4 3 2\n"   // z = -1
    "f 5 6 7 8\n"   // z = +1
    "f 1 2 6 5\n"   // y = -1
    "f 2 3 7 6\n"   // x = +1
    "f 3 4 8 7\n"   // y = +1
    "f 4 1 5 8\n";  // x = -1

struct Expected {
  double t;
  int triangle;  // -1: miss
};

// Rays with comments, blank lines, tabs, signs and exponents, and what each
// must give (t in units of the direction's length).
constexpr const char* kCubeRays =
    "# ox oy oz dx dy dz\n"
    "0.5 -0.5 5  0 0 -1\n"        // top, y < x: triangle 2, t 4
    "\n"
    "-0.5 0.5 5  0 0 -2\n"        // top, y > x: triangle 3, unnormalised direction: t 2
    "   # indented comment\n"
    "4 0.5 -0.25\t-1 0 0\n"       // x = +1 face, z < y: triangle 6, t 3
    "0.3 -0.6 -3  0 0 +1\n"       // bottom, y < x: triangle 1, t 2
    "0.1 0.2 0.3  0 -1e0 0\n"     // from inside to y = -1, z > x: triangle 5, t 1.2
    "0 0 5  1 0 0\n"              // passes above the cube: miss
    "0 0 5  0 0 1\n";             // points away: miss
const std::vector<Expected> kCubeExpected = {{4.0, 2}, {2.0, 3}, {3.0, 6}, {2.0, 1}, {1.2, 5}, {0, -1}, {0, -1}};

void check_cube_hits(const std::string& output) {
  const auto lines = lines_of(output);
  REQUIRE(lines.size() == kCubeExpected.size());
  for (size_t i = 0; i < lines.size(); ++i) {
    CAPTURE(i);
    CAPTURE(lines[i]);
    std::istringstream in(lines[i]);
    double t = 0;
    long long tri = 0;
    std::string rest;
    REQUIRE(static_cast<bool>(in >> t >> tri));
    CHECK(!(in >> rest));  // exactly two fields
    if (kCubeExpected[i].triangle < 0) {
      CHECK(lines[i] == "-1 -1");
    } else {
      CHECK(tri == kCubeExpected[i].triangle);
      CHECK(t == doctest::Approx(kCubeExpected[i].t).epsilon(1e-6));
    }
  }
}

bool one_line(const std::string& text) {
  return !text.empty() && text.back() == '\n' && text.find('\n') == text.size() - 1;
}

// --- quickstart -------------------------------------------------------------

struct ManifestRow {
  std::string sensor;
  uint64_t frame = 0;
  double start = 0, end = 0, available = 0;
  std::string file;
};

std::vector<ManifestRow> read_manifest(const fs::path& path) {
  const auto lines = lines_of(slurp(path));
  REQUIRE(!lines.empty());
  CHECK(lines[0] == "sensor,frame,start_s,end_s,available_s,file");
  std::vector<ManifestRow> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    CAPTURE(lines[i]);
    std::vector<std::string> f;
    std::istringstream in(lines[i]);
    for (std::string cell; std::getline(in, cell, ',');) f.push_back(cell);
    REQUIRE(f.size() == 6);
    rows.push_back({f[0], std::stoull(f[1]), std::stod(f[2]), std::stod(f[3]), std::stod(f[4]), f[5]});
  }
  return rows;
}

// quickstart's cameras, as its --help and header document them.
struct CameraTiming {
  const char* name;
  double rate, window, lag;
};
constexpr CameraTiming kQuickstartCameras[] = {
    {"front", 30, 0, 0}, {"rear", 30, 0, 0}, {"left", 10, 0.01, 0.05}, {"right", 10, 0.01, 0.05}};

// Frame k is delivered iff k / rate + window + lag <= the simulated time.
uint64_t expected_frames(const CameraTiming& c, double seconds) {
  uint64_t k = 0;
  while (static_cast<double>(k) / c.rate + c.window + c.lag <= seconds + 1e-9) ++k;
  return k;
}

std::string frame_file(const std::string& sensor, uint64_t k, const std::string& ext) {
  char name[32];
  std::snprintf(name, sizeof name, "%06llu", static_cast<unsigned long long>(k));
  return sensor + "/" + name + ext;
}

// Names of the files in `dir` with extension `ext`, sorted.
std::vector<std::string> files_with(const fs::path& dir, const std::string& ext) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ext) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Every file a quickstart run wrote, relative to its output directory, with
// its bytes.
std::map<std::string, std::string> output_files(const fs::path& out) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.is_regular_file()) files[fs::relative(e.path(), out).string()] = slurp(e.path());
  return files;
}

std::string quickstart(const std::string& args) { return quote(tool("quickstart")) + " " + args; }

// plan.txt's sensor list ("  <id> <name>: ..." lines after "sensors (")
// names exactly `names`, and every id its plan's groups schedule is listed.
void check_plan_lists_every_sensor(const std::string& plan, std::set<std::string> names) {
  std::set<std::string> listed_names, listed_ids, scheduled_ids;
  bool in_list = false;
  for (const auto& line : lines_of(plan)) {
    if (line.rfind("sensors (", 0) == 0) in_list = true;
    else if (line.empty()) in_list = false;
    else if (in_list) {
      std::istringstream in(line);
      std::string id, name;
      in >> id >> name;
      listed_ids.insert(id);
      listed_names.insert(name.substr(0, name.find(':')));
    }
    for (size_t at = line.find(": sensors"); at != std::string::npos; at = line.find(": sensors", at + 1)) {
      std::istringstream in(line.substr(at + 9, line.find(']', at) - at - 9));
      for (std::string id; in >> id;) scheduled_ids.insert(id);
    }
  }
  CHECK(listed_names == names);
  REQUIRE(!scheduled_ids.empty());
  for (const auto& id : scheduled_ids) CHECK_MESSAGE(listed_ids.count(id), "sensor " << id << " is not listed");
}

// quickstart's hood camera, as its header and --help document it: 30 Hz,
// no window or lag; the default sky (0.5, 0.7, 1.0) (sensors/camera.hpp);
// eq. 3.5 noise with sigma1 0.0325, sigma2 0.00627, then sRGB.
constexpr CameraTiming kQuickstartHood{"hood", 30, 0, 0};
constexpr double kHoodSky[3] = {0.5, 0.7, 1.0};
constexpr double kHoodSigma1 = 0.0325, kHoodSigma2 = 0.00627;

// The sRGB transfer function (IEC 61966-2-1) and its derivative, on [0, 1].
double srgb(double v) { return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055; }
double srgb_slope(double v) { return v <= 0.0031308 ? 12.92 : 1.055 / 2.4 * std::pow(v, 1 / 2.4 - 1); }

struct Rgb8Image {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> pixels;  // RGB, rows top to bottom
  const uint8_t* at(uint32_t x, uint32_t y) const { return &pixels[(size_t(y) * width + x) * 3]; }
};

// Reads a PNG with libpng, after checking its header is an 8-bit RGB image.
Rgb8Image read_rgb_png(const fs::path& path) {
  const std::string bytes = slurp(path);
  REQUIRE(bytes.size() > 33);
  REQUIRE(bytes.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  REQUIRE(bytes.substr(12, 4) == "IHDR");
  CHECK(static_cast<uint8_t>(bytes[24]) == 8);  // bit depth
  CHECK(static_cast<uint8_t>(bytes[25]) == 2);  // colour type RGB
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  REQUIRE_MESSAGE(png_image_begin_read_from_file(&image, path.string().c_str()), image.message);
  image.format = PNG_FORMAT_RGB;
  Rgb8Image out;
  out.width = image.width;
  out.height = image.height;
  out.pixels.resize(PNG_IMAGE_SIZE(image));
  const int ok = png_image_finish_read(&image, nullptr, out.pixels.data(), 0, nullptr);
  CHECK_MESSAGE(ok, image.message);
  png_image_free(&image);
  // The header's width and height (big-endian) agree with libpng's.
  const auto be32 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<uint8_t>(bytes[at + i]);
    return v;
  };
  CHECK(be32(16) == out.width);
  CHECK(be32(20) == out.height);
  return out;
}

// quickstart's lockstep sensors, as its header documents them.
constexpr CameraTiming kQuickstartGps{"gps", 10, 0, 0.1};
constexpr CameraTiming kQuickstartImu{"imu", 100, 0, 0};

// A CSV with a known header: rows of numbers.
std::vector<std::vector<double>> read_csv(const fs::path& path, const std::string& header) {
  const auto lines = lines_of(slurp(path));
  REQUIRE(!lines.empty());
  CHECK(lines[0] == header);
  const size_t columns = static_cast<size_t>(std::count(header.begin(), header.end(), ',')) + 1;
  std::vector<std::vector<double>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    CAPTURE(lines[i]);
    std::vector<double> row;
    std::istringstream in(lines[i]);
    for (std::string cell; std::getline(in, cell, ',');) row.push_back(std::stod(cell));
    REQUIRE(row.size() == columns);
    rows.push_back(row);
  }
  return rows;
}

// gps.csv and imu.csv of a quickstart run of `seconds`: the rows the timing
// rules allow, at the frame times, with values the circle drive explains.
void check_quickstart_lockstep(const fs::path& out, double seconds) {
  const auto gps = read_csv(out / "gps.csv", "frame,t,latitude_deg,longitude_deg,altitude_m,east_m,north_m,up_m");
  REQUIRE(gps.size() == expected_frames(kQuickstartGps, seconds));
  for (size_t k = 0; k < gps.size(); ++k) {
    CAPTURE(k);
    const auto& r = gps[k];
    CHECK(r[0] == double(k));
    CHECK(std::abs(r[1] - double(k) / kQuickstartGps.rate) <= 1e-6);
    // The antenna circles 25 m around the scene centre, the local origin
    // (42.283 N, 71.35 W); noise sigma 0.5 m horizontally: 5 sigma = 2.5 m.
    CHECK(std::abs(std::hypot(r[5], r[6]) - 25.0) <= 2.5);
    CHECK(std::abs(r[2] - 42.283) <= 30.0 / 111e3);
    CHECK(std::abs(r[3] + 71.35) <= 30.0 / 82e3);
    CHECK(std::abs(r[4] - r[7]) <= 1e-3);  // within 30 m, height = up to ~1e-4 m
    CHECK(std::abs(r[7]) <= 30.0);
  }
  const auto imu = read_csv(out / "imu.csv", "t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z");
  REQUIRE(imu.size() == expected_frames(kQuickstartImu, seconds));
  REQUIRE(imu.size() >= 3);
  for (size_t k = 0; k < imu.size(); ++k) {
    CAPTURE(k);
    const auto& r = imu[k];
    CHECK(std::abs(r[0] - double(k) / kQuickstartImu.rate) <= 1e-6);
    // Noise sigma 0.0075 m/s^2 and 0.001 rad/s (+ a slow drift): 0.1 and 0.01 are >10 sigma.
    CHECK(std::abs(r[3] - 9.81) <= 0.1);
    CHECK(std::abs(r[4]) <= 0.01);
    CHECK(std::abs(r[5]) <= 0.01);
    // The car is created moving (World::set_vehicle_input before the first
    // step), so from the first row on: centripetal v^2 / R = 2.56 m/s^2 to the
    // left (+y), yaw rate v / R = 0.32 rad/s, and |a| well under 3 g.
    CHECK(std::abs(r[1]) <= 0.1);
    CHECK(std::abs(r[2] - 2.56) <= 0.1);
    CHECK(std::abs(r[6] - 0.32) <= 0.01);
    CHECK(std::hypot(r[1], r[2], r[3]) < 3 * 9.80665);
  }
}
}  // namespace

TEST_CASE("tools: raycast gives hand-computed t and triangle index on an OBJ cube") {
  TempDir dir;
  spit(dir / "cube.obj", kCubeObj);
  spit(dir / "rays.txt", kCubeRays);

  SUBCASE("to stdout") {
    const Run r = run(dir, quote(tool("raycast")) + " cube.obj rays.txt");
    INFO(r.err);
    REQUIRE(r.code == 0);
    check_cube_hits(r.out);
  }
  SUBCASE("to DIR/hits.txt with --out, creating DIR") {
    const Run r = run(dir, quote(tool("raycast")) + " --out results/nested cube.obj rays.txt --device-kind any");
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK(r.out.empty());
    REQUIRE(fs::exists(dir / "results/nested/hits.txt"));
    check_cube_hits(slurp(dir / "results/nested/hits.txt"));
  }
  SUBCASE("t is printed with enough digits to round-trip a float") {
    // Hit at t = 1/3 (direction length 3 over distance 1): not a short decimal.
    spit(dir / "third.txt", "0.5 -0.5 2  0 0 -3\n");
    const Run r = run(dir, quote(tool("raycast")) + " cube.obj third.txt");
    INFO(r.err);
    REQUIRE(r.code == 0);
    std::istringstream in(r.out);
    std::string t_text;
    int tri = -2;
    in >> t_text >> tri;
    CHECK(tri == 2);
    const float t = std::strtof(t_text.c_str(), nullptr);
    CHECK(t == doctest::Approx(1.0 / 3.0).epsilon(1e-6));
    char again[32];
    std::snprintf(again, sizeof again, "%.9g", static_cast<double>(t));
    CHECK(t_text == again);
    CHECK(t_text.size() >= 10);  // "0.333333343"-like, not "0.333333"
  }
  SUBCASE("an empty ray file gives empty output") {
    spit(dir / "none.txt", "# nothing\n\n");
    const Run r = run(dir, quote(tool("raycast")) + " cube.obj none.txt");
    CHECK(r.code == 0);
    CHECK(r.out.empty());
  }
}

TEST_CASE("tools: every tool has --help (exit 0) and rejects unknown options (exit 2, one line)") {
  TempDir dir;
  for (const std::string name : {"raycast", "quickstart"}) {
    CAPTURE(name);
    REQUIRE(fs::exists(tool(name)));
    const Run help = run(dir, quote(tool(name)) + " --help");
    CHECK(help.code == 0);
    CHECK(help.out.rfind("usage: " + name, 0) == 0);
    CHECK(help.out.find("--out") != std::string::npos);
    CHECK(help.err.empty());

    const Run bad = run(dir, quote(tool(name)) + " --no-such-option");
    CHECK(bad.code == 2);
    CHECK(one_line(bad.err));
    CHECK(bad.err.find("--no-such-option") != std::string::npos);
  }
  // raycast's help documents both file formats and the output.
  const Run help = run(dir, quote(tool("raycast")) + " --help");
  for (const char* word : {"OBJ", "PLY", "STL", "OFF", "ox oy oz dx dy dz", "#", "-1 -1", "%.9g"})
    CHECK_MESSAGE(help.out.find(word) != std::string::npos, word);

  // Other usage errors exit 2 too.
  CHECK(run(dir, quote(tool("raycast")) + " only-one-argument").code == 2);
  CHECK(run(dir, quote(tool("raycast")) + " a b --device-kind fpga").code == 2);
  CHECK(run(dir, quote(tool("quickstart")) + " --width 0").code == 2);
  CHECK(run(dir, quote(tool("quickstart")) + " --seed x").code == 2);
}

// Every executable parses its command line through engine/base/cli.hpp over
// CLI11, so each behaves alike; this checks all of them, not a sample.
TEST_CASE("tools: every executable's command line: --help, and bad numbers and options exit 2 with one line") {
  TempDir dir;
  // The arguments that reach each program's options (sensorcl's are under `run`).
  const std::vector<std::pair<std::string, std::string>> programs = {
      {"raycast", ""},        {"quickstart", ""},     {"camera_lens", ""},     {"camera_noise", ""},
      {"custom_sensor", ""},  {"imu_stationary", ""}, {"lidar_walls", ""},     {"reference_scene", ""},
      {"track_navigation", ""},  {"street_scene", ""},
      {"sensorcl-bench", ""}, {"mcap_record_sample", ""}, {"asset_compare", "m.obj "},
      {"sensorcl", "run scenario.json "}, {"sensorcl", "sweep scenario.json --seeds 1..2 "}};
  for (const auto& entry : programs) {
    const std::string& name = entry.first;  // not a structured binding: CAPTURE (clang < 16)
    const std::string& prefix = entry.second;
    CAPTURE(name);
    REQUIRE(fs::exists(tool(name)));
    const std::string program = quote(tool(name)) + " " + prefix;
    const Run help = run(dir, program + "--help");
    CHECK(help.code == 0);
    CHECK(help.out.rfind("usage: " + name, 0) == 0);
    CHECK(help.err.empty());
    const bool has_seed = help.out.find("--seed N") != std::string::npos;
    // Everything writes files, so everything but raycast and asset_compare (stdout) takes --out.
    if (name != "raycast" && name != "asset_compare") CHECK(help.out.find("--out DIR") != std::string::npos);

    std::vector<std::string> bad = {"--no-such-option", "--out"};  // unknown; a value missing
    if (has_seed)
      for (const char* seed : {"-1", "1e300", "nan", "3x", "0x10", "' 5'", "18446744073709551616", "''"})
        bad.push_back("--seed " + std::string(seed));
    for (const std::string& args : bad) {
      CAPTURE(args);
      const Run r = run(dir, program + args);
      CHECK(r.code == 2);
      CHECK(one_line(r.err));
      CHECK(r.err.rfind(name + ": ", 0) == 0);
      const std::string option = args.substr(0, args.find(' '));
      CHECK_MESSAGE(r.err.find(option) != std::string::npos, r.err);
    }
  }
  // The seed takes every 64-bit value: a bad one is refused before any work,
  // the largest is accepted (the run fails later only for its missing file).
  const Run max_seed = run(dir, quote(tool("sensorcl")) + " run no-such.json --seed 18446744073709551615");
  CHECK(max_seed.code == 2);
  CHECK(max_seed.err.find("no-such.json") != std::string::npos);
}

TEST_CASE("tools: raycast errors name the missing file or the malformed line, exit 1") {
  TempDir dir;
  spit(dir / "cube.obj", kCubeObj);
  spit(dir / "rays.txt", kCubeRays);

  SUBCASE("missing mesh file") {
    const Run r = run(dir, quote(tool("raycast")) + " no_such_mesh.obj rays.txt");
    CHECK(r.code == 1);
    CHECK(r.out.empty());
    CHECK(r.err.find("no_such_mesh.obj") != std::string::npos);
  }
  SUBCASE("missing ray file") {
    const Run r = run(dir, quote(tool("raycast")) + " cube.obj no_such_rays.txt");
    CHECK(r.code == 1);
    CHECK(r.err.find("no_such_rays.txt") != std::string::npos);
  }
  SUBCASE("a ray file saved as UTF-16") {
    std::string wide;
    for (char c : std::string(kCubeRays)) wide += std::string{'\0', c};  // UTF-16BE without a byte order mark
    spit(dir / "wide.txt", wide);
    const Run r = run(dir, quote(tool("raycast")) + " cube.obj wide.txt");
    CHECK(r.code == 1);
    CHECK(one_line(r.err));
    CHECK(r.err.find("wide.txt: the file is UTF-16BE text") != std::string::npos);
  }
  // Line 4 is bad in each (comment and blank lines count).
  const std::string good = "# header\n0 0 5 0 0 -1\n\n";
  for (const std::string bad : {"1 2 3 4 5\n", "1 2 3 4 5 6 7\n", "1 2 three 0 0 1\n", "0 0 0 0 0 0\n",
                                "1 2 3 nan 0 1\n", "1 2 3 inf 0 1\n", "1 2 3 0x 0 1\n"}) {
    CAPTURE(bad);
    spit(dir / "bad.txt", good + bad + "0 0 5 0 0 -1\n");
    const Run r = run(dir, quote(tool("raycast")) + " cube.obj bad.txt");
    CHECK(r.code == 1);
    CHECK(r.out.empty());  // nothing half-written
    CHECK(r.err.find("bad.txt:4") != std::string::npos);
  }
}

TEST_CASE("tools: quickstart delivers exactly the frames the timing rules allow, each an EXR in the manifest") {
  TempDir dir;
  const Run r = run(dir, quickstart("--seconds 0.5 --width 32 --height 18 --hood-width 64 --hood-height 36 --out out"));
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  const fs::path out = dir / "out";
  const auto rows = read_manifest(out / "manifest.csv");

  // Delivery order: availability times never go back.
  std::map<std::string, std::vector<ManifestRow>> by_sensor;
  double last_available = 0;
  for (const auto& row : rows) {
    CHECK(row.available >= last_available - 1e-9);
    last_available = row.available;
    by_sensor[row.sensor].push_back(row);
  }
  CHECK(by_sensor.size() == 6);
  // Depth cameras, lidar (k / 10 + 0.1 <= 0.5, k = 0..4), hood camera (k / 30 <= 0.5, k = 0..15).
  CHECK(rows.size() == 16 + 16 + 5 + 5 + 5 + 16);

  // The roof lidar: one binary PCD per frame, of points of the scene.
  const auto& scans = by_sensor["lidar"];
  REQUIRE(scans.size() == 5);
  for (uint64_t k = 0; k < scans.size(); ++k) {
    CAPTURE(k);
    CHECK(scans[k].frame == k);
    CHECK(std::abs(scans[k].available - (k / 10.0 + 0.1)) <= 1e-6);
    CHECK(scans[k].file == frame_file("lidar", k, ".pcd"));
    const auto points = sensorcl::read_pcd(out / scans[k].file);
    CHECK(points.size() > 20000);  // 2250 x 32 beams, most of the lower channels hit the ground
    for (size_t i = 0; i < points.size(); i += 97) {
      CHECK(points[i].ring < 32);
      CHECK(points[i].time >= 0.0f);
      CHECK(points[i].time < 0.1f);
      CHECK(std::sqrt(points[i].x * points[i].x + points[i].y * points[i].y + points[i].z * points[i].z) <= 100.5f);
    }
  }

  for (const auto& cam : kQuickstartCameras) {
    const std::string name = cam.name;
    CAPTURE(name);
    const uint64_t n = expected_frames(cam, 0.5);
    CHECK(n == (cam.rate == 30 ? 16u : 5u));  // 30 Hz: k = 0..15; 10 Hz: k / 10 + 0.06 <= 0.5, k = 0..4
    const auto& got = by_sensor[cam.name];
    REQUIRE(got.size() == n);
    for (uint64_t k = 0; k < n; ++k) {
      CAPTURE(k);
      const ManifestRow& row = got[k];
      CHECK(row.frame == k);
      // Written with 6 decimals.
      CHECK(std::abs(row.start - static_cast<double>(k) / cam.rate) <= 1e-6);
      CHECK(std::abs(row.end - (row.start + cam.window)) <= 1e-6);
      CHECK(std::abs(row.available - (row.end + cam.lag)) <= 1e-6);
      CHECK(row.file == frame_file(cam.name, k, ".exr"));
      REQUIRE(fs::exists(out / row.file));
      const sensorcl::Channel range = sensorcl::read_exr(out / row.file);
      CHECK(range.name == "range");
      REQUIRE(range.width == 32);
      REQUIRE(range.height == 18);
      REQUIRE(range.components == 1);
      // Hits lie within the camera's 200 m; everything else is +inf.
      size_t bad = 0, hits = 0;
      for (float v : range.floats()) {
        if (std::isfinite(v)) {
          ++hits;
          bad += !(v > 0.0f && v <= 200.0f);
        } else {
          bad += !(std::isinf(v) && v > 0);
        }
      }
      CHECK(bad == 0);
      CHECK(hits > 0);
      if (std::string(cam.name) == "front") {
        // The lower half of the image looks down at the ground.
        size_t ground = 0, lower = 0;
        for (uint32_t y = range.height / 2; y < range.height; ++y)
          for (uint32_t x = 0; x < range.width; ++x, ++lower) {
            const float v = range.at(x, y);
            ground += std::isfinite(v) && v > 0.0f && v < 200.0f;
          }
        CHECK(ground >= lower * 9 / 10);
      }
      // A PNG preview for every 10th frame only.
      const fs::path png = out / frame_file(cam.name, k, ".png");
      CHECK(fs::exists(png) == (k % 10 == 0));
      if (k % 10 == 0) CHECK(slurp(png).substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
    }
    // Nothing but the listed frames in the sensor's directory.
    std::vector<std::string> listed;
    for (const auto& row : got) listed.push_back(fs::path(row.file).filename().string());
    CHECK(files_with(out / cam.name, ".exr") == listed);
    // The summary gives the count.
    bool reported = false;
    for (const auto& line : lines_of(r.out))
      if (line.find(std::string(" ") + cam.name + " ") != std::string::npos &&
          line.find(std::string(" ").append(std::to_string(n)).append(" frames")) != std::string::npos)
        reported = true;
    CHECK_MESSAGE(reported, r.out);
  }
  // The hood camera: one 8-bit RGB PNG per frame, a real render of the
  // scene through the noise and sRGB filters.
  {
    const uint64_t n = expected_frames(kQuickstartHood, 0.5);
    CHECK(n == 16);
    const auto& got = by_sensor["hood"];
    REQUIRE(got.size() == n);
    std::vector<std::string> listed;
    // Pure-sky pixels (B saturated: only an unmixed sky pixel, linear blue
    // 1.0, gets there with its noise) over all frames.
    double sky_n = 0, sky_r = 0, sky_g = 0, sky_r2 = 0;
    for (uint64_t k = 0; k < n; ++k) {
      CAPTURE(k);
      const ManifestRow& row = got[k];
      CHECK(row.frame == k);
      CHECK(std::abs(row.start - static_cast<double>(k) / kQuickstartHood.rate) <= 1e-6);
      CHECK(std::abs(row.end - row.start) <= 1e-6);
      CHECK(std::abs(row.available - row.start) <= 1e-6);
      CHECK(row.file == frame_file("hood", k, ".png"));
      listed.push_back(fs::path(row.file).filename().string());
      REQUIRE(fs::exists(out / row.file));
      const Rgb8Image img = read_rgb_png(out / row.file);
      REQUIRE(img.width == 64);
      REQUIRE(img.height == 36);
      REQUIRE(img.pixels.size() == 64u * 36u * 3u);
      // Not uniform: sky, trees and ground give a spread far above the noise.
      double sum = 0, sum2 = 0;
      for (uint8_t v : img.pixels) sum += v, sum2 += double(v) * v;
      const double count = static_cast<double>(img.pixels.size());
      const double sd = std::sqrt(std::max(0.0, sum2 / count - (sum / count) * (sum / count)));
      CHECK(sd > 15.0);
      // Bluish = B above R by 30 levels: the sky (R ~ 188, B 255) is; the
      // ground (albedo 0.35, 0.3, 0.2), bark and foliage are not.
      const auto bluish = [](const uint8_t* p) { return int(p[2]) > int(p[0]) + 30; };
      uint32_t top = 0, bottom = 0;
      for (uint32_t x = 0; x < img.width; ++x) {
        top += bluish(img.at(x, 0));
        bottom += bluish(img.at(x, img.height - 1));
      }
      CHECK(top >= img.width / 2);  // the top row looks ~21 degrees up: mostly sky
      CHECK(bottom == 0);           // the bottom row looks ~21 degrees down at the ground 3 m ahead
      for (uint32_t y = 0; y < img.height / 3; ++y)
        for (uint32_t x = 0; x < img.width; ++x) {
          const uint8_t* p = img.at(x, y);
          if (p[2] != 255) continue;
          sky_n += 1;
          sky_r += p[0];
          sky_g += p[1];
          sky_r2 += double(p[0]) * p[0];
        }
    }
    CHECK(files_with(out / "hood", ".png") == listed);
    // The sky reads sRGB(0.5, 0.7) on average, with eq. 3.5's noise
    // (sigma^2 = sigma1^2 v + sigma2^2 at v = 0.5) through sRGB's slope.
    REQUIRE(sky_n >= 200);
    const double mean_r = sky_r / sky_n, mean_g = sky_g / sky_n;
    const double sd_r = std::sqrt(sky_r2 / sky_n - mean_r * mean_r);
    CHECK(std::abs(mean_r - 255 * srgb(kHoodSky[0])) < 1.0);
    CHECK(std::abs(mean_g - 255 * srgb(kHoodSky[1])) < 1.0);
    const double sd_expected =
        255 * srgb_slope(kHoodSky[0]) * std::sqrt(kHoodSigma1 * kHoodSigma1 * kHoodSky[0] + kHoodSigma2 * kHoodSigma2);
    CHECK(sd_r > 0.85 * sd_expected);
    CHECK(sd_r < 1.15 * sd_expected);
  }
  for (const auto& s : {kQuickstartHood}) {
    const uint64_t n = expected_frames(s, 0.5);
    bool reported = false;
    for (const auto& line : lines_of(r.out))
      if (line.find(std::string(" ") + s.name + " ") != std::string::npos &&
          line.find(std::string(" ").append(std::to_string(n)).append(" frames")) != std::string::npos)
        reported = true;
    CHECK_MESSAGE(reported, r.out);
  }

  // GPS and IMU: their CSVs, and their counts in the summary.
  check_quickstart_lockstep(out, 0.5);
  CHECK(expected_frames(kQuickstartGps, 0.5) == 5);   // k / 10 + 0.1 <= 0.5
  CHECK(expected_frames(kQuickstartImu, 0.5) == 51);  // k / 100 <= 0.5
  for (const auto& s : {kQuickstartGps, kQuickstartImu}) {
    const uint64_t n = expected_frames(s, 0.5);
    bool reported = false;
    for (const auto& line : lines_of(r.out))
      if (line.find(std::string(" ") + s.name + " ") != std::string::npos &&
          line.find(std::string(" ").append(std::to_string(n)).append(" frames")) != std::string::npos)
        reported = true;
    CHECK_MESSAGE(reported, r.out);
  }
  CHECK(r.out.find("devices used") != std::string::npos);
  CHECK(r.out.find("wall time") != std::string::npos);
  CHECK(r.out.find("real-time factor") != std::string::npos);

  // plan.txt: the schedule and per-device work, summing to every frame.
  const std::string plan = slurp(out / "plan.txt");
  CHECK(plan.find("plan:") != std::string::npos);
  CHECK(plan.find("device 0") != std::string::npos);
  CHECK(plan.find("30 Hz") != std::string::npos);
  CHECK(plan.find("10 Hz") != std::string::npos);
  uint64_t rendered = 0;
  for (const auto& line : lines_of(plan)) {
    const auto at = line.find(" frames rendered");
    if (at == std::string::npos) continue;
    const auto colon = line.rfind(": ", at);
    REQUIRE(colon != std::string::npos);
    rendered += std::stoull(line.substr(colon + 2, at - colon - 2));
  }
  CHECK(rendered == rows.size());
  check_plan_lists_every_sensor(plan, {"front", "rear", "left", "right", "gps", "imu", "lidar", "hood"});
}

TEST_CASE("tools: quickstart is deterministic: the same seed gives byte-identical files, another seed not") {
  TempDir dir;
  const std::string args = "--seconds 0.3 --width 32 --height 18 --hood-width 32 --hood-height 18 ";
  const Run a = run(dir, quickstart(args + "--seed 3 --out a"));
  const Run b = run(dir, quickstart(args + "--seed 3 --out b"));
  const Run c = run(dir, quickstart(args + "--seed 4 --out c"));
  INFO(a.err << b.err << c.err);
  REQUIRE(a.code == 0);
  REQUIRE(b.code == 0);
  REQUIRE(c.code == 0);
  auto fa = output_files(dir / "a"), fb = output_files(dir / "b"), fc = output_files(dir / "c");
  // plan.txt is the same too (it holds no timings); only stdout has wall times.
  REQUIRE(fa.size() == fb.size());
  // EXRs (k / 30 <= 0.3; k / 10 + 0.06 <= 0.3), PNGs of frame 0, manifest, plan,
  // gps.csv, imu.csv, lidar PCDs (k / 10 + 0.1 <= 0.3), hood PNGs (k / 30 <= 0.3),
  // one camera_info.yaml per camera directory (4 depth cameras and the hood).
  CHECK(fa.size() == 10 + 10 + 3 + 3 + 4 + 2 + 2 + 3 + 10 + 5);
  for (const char* camera : {"front", "rear", "left", "right", "hood"})
    CHECK(fa.count(std::string(camera) + "/camera_info.yaml") == 1);
  CHECK(fa.count("hood/000009.png") == 1);
  for (const auto& entry : fa) {
    const auto& [name, bytes] = entry;
    const std::string& file = name;  // clang before 16 cannot CAPTURE a structured binding
    CAPTURE(file);
    REQUIRE(fb.count(name));
    CHECK(bytes == fb[name]);
  }
  CHECK(fa["manifest.csv"] == fc["manifest.csv"]);  // timing does not depend on the seed
  CHECK(fa["front/000000.exr"] != fc["front/000000.exr"]);  // the scene does
  CHECK(fa["hood/000000.png"] != fc["hood/000000.png"]);
  CHECK(fa["gps.csv"] != fc["gps.csv"]);                    // and the noise
  CHECK(fa["imu.csv"] != fc["imu.csv"]);
  check_quickstart_lockstep(dir / "a", 0.3);

  // Any device count gives the same bytes: two single-core PoCL devices.
  const Run two = run(dir, "POCL_DEVICES='pthread pthread' POCL_MAX_PTHREAD_COUNT=1 " +
                               quickstart(args + "--seed 3 --devices 2 --out two"));
  if (two.code == 1 && two.err.find("devices requested") != std::string::npos) {
    MESSAGE("only one OpenCL device here; the two-device comparison is skipped: " << two.err);
  } else {
    INFO(two.err);
    REQUIRE(two.code == 0);
    CHECK(two.out.find("devices used: 2") != std::string::npos);
    auto f2 = output_files(dir / "two");
    for (const auto& entry : fa) {
      const auto& [name, bytes] = entry;
      const std::string& file = name;  // clang before 16 cannot CAPTURE a structured binding
      CAPTURE(file);
      if (name == "plan.txt") continue;  // the schedule differs
      CHECK(bytes == f2[name]);
    }
  }
}

TEST_CASE("tools: quickstart into a used directory leaves only this run's frames") {
  TempDir dir;
  const std::string args = "--width 16 --height 9 --hood-width 16 --hood-height 9 --out out ";
  REQUIRE(run(dir, quickstart(args + "--seconds 0.5")).code == 0);
  spit(dir / "out/front/notes.txt", "mine\n");
  const Run r = run(dir, quickstart(args + "--seconds 0.2"));
  INFO(r.err);
  REQUIRE(r.code == 0);
  const auto rows = read_manifest(dir / "out/manifest.csv");
  size_t front_rows = 0;
  for (const auto& row : rows) front_rows += row.sensor == "front";
  CHECK(front_rows == expected_frames(kQuickstartCameras[0], 0.2));  // 7: k = 0..6
  CHECK(files_with(dir / "out/front", ".exr").size() == front_rows);
  CHECK(files_with(dir / "out/front", ".png").size() == 1);
  CHECK(files_with(dir / "out/hood", ".png").size() == expected_frames(kQuickstartHood, 0.2));  // 7
  CHECK(fs::exists(dir / "out/front/notes.txt"));  // not a frame file: kept
}

TEST_CASE("tools: quickstart exits 1 with one line when --devices asks for more than exist; usage errors exit 2") {
  TempDir dir;
  const Run many = run(dir, quickstart("--devices 99 --seconds 0.1 --width 8 --height 8 --out out"));
  CHECK(many.code == 1);
  CHECK(one_line(many.err));
  CHECK(many.err.rfind("quickstart: ", 0) == 0);
  CHECK(many.err.find("99") != std::string::npos);
  CHECK(many.err.find("device") != std::string::npos);
  CHECK(!fs::exists(dir / "out/manifest.csv"));

  const Run help = run(dir, quickstart("--help"));
  CHECK(help.code == 0);
  CHECK(help.err.empty());
  for (const char* word : {"--out", "--seconds", "--seed", "--devices", "--width", "--height", "--hood-width",
                           "--hood-height", "manifest.csv", "plan.txt", ".exr", "+inf", "gps.csv", "imu.csv",
                           "hood/", ".pcd"})
    CHECK_MESSAGE(help.out.find(word) != std::string::npos, word);

  for (const std::string bad : {"--no-such-option", "--seconds 0", "--seconds -1", "--seconds x", "--devices -1",
                                "--devices two", "--height 0", "--width 100000", "--hood-width 0",
                                "--hood-height 100000", "--hood-width 16 --hood-height 64", "stray"}) {
    CAPTURE(bad);
    const Run r = run(dir, quickstart(bad));
    CHECK(r.code == 2);
    CHECK(one_line(r.err));
  }
}

namespace {

// Every tool with arguments for a short run that writes under --out.
struct ToolRun {
  const char* name;
  const char* args;  // before "--out DIR"
};
const ToolRun kShortRuns[] = {
    {"raycast", "cube.obj rays.txt"},
    {"quickstart", "--seconds 0.05 --width 8 --height 8 --hood-width 16 --hood-height 9"},
    {"reference_scene", ""},
    {"custom_sensor", "--seconds 0.2"},
    {"imu_stationary", "--seconds 0.04"},
    {"camera_lens", "--width 32 --height 18"},
    {"camera_noise", "--width 32 --height 32 --frames 1 --bins 4"},
    {"lidar_walls", ""},
    {"sensorcl-bench", "lockstep --quick --sim-seconds 0.01"},
};

}  // namespace

TEST_CASE("tools: an --out that cannot be written gives exit 1 and one line naming it, for every tool") {
  TempDir dir;
  spit(dir / "cube.obj", kCubeObj);
  spit(dir / "rays.txt", kCubeRays);
  spit(dir / "a_file", "not a directory\n");
  // Tests run as root, which a read-only mode does not stop: a path under a
  // regular file cannot be created, and /proc/self is a directory in which
  // no file can be created.
  for (const std::string out : {"a_file/out", "/proc/self"}) {
    for (const ToolRun& t : kShortRuns) {
      CAPTURE(out);
      CAPTURE(t.name);
      const Run r = run(dir, quote(tool(t.name)) + " " + t.args + " --out " + quote(out));
      INFO(r.out);
      CHECK(r.code == 1);
      CHECK(one_line(r.err));
      CHECK(r.err.find(out) != std::string::npos);
    }
  }
}

TEST_CASE("tools: a write that fails (disk full) is an error, not a silent success") {
  TempDir dir;
  fs::create_directories(dir / "out");
  fs::create_symlink("/dev/full", dir / "out/speed.csv");
  const Run r = run(dir, quote(tool("custom_sensor")) + " --seconds 0.2 --out out");
  CHECK(r.code == 1);
  CHECK(one_line(r.err));
  CHECK(r.err.find("speed.csv") != std::string::npos);
  CHECK(r.out.find("written") == std::string::npos);
}

TEST_CASE("tools: every numeric option rejects NaN, infinities, negatives and huge values (exit 2, one line)") {
  TempDir dir;
  const struct {
    const char* tool;
    const char* prefix;  // arguments the tool needs before the option
    std::vector<const char*> options;
  } kNumeric[] = {
      {"camera_lens", "", {"--width", "--height", "--hfov", "--supersample"}},
      {"camera_noise", "", {"--seed", "--width", "--height", "--frames", "--bins"}},
      {"custom_sensor", "", {"--seed", "--seconds"}},
      {"imu_stationary", "", {"--seed", "--seconds"}},
      {"quickstart", "", {"--seconds", "--seed", "--devices", "--width", "--height", "--hood-width", "--hood-height"}},
      {"raycast", "a.obj rays.txt", {"--device"}},
      {"reference_scene", "", {"--seed"}},
      {"sensorcl-bench", "lidar", {"--sim-seconds", "--max-count", "--max-pixels", "--seed"}},
  };
  for (const auto& t : kNumeric) {
    for (const char* option : t.options) {
      for (const char* value : {"nan", "inf", "-inf", "-1", "1e300", "18446744073709551616", "3x", ""}) {
        CAPTURE(t.tool);
        CAPTURE(option);
        CAPTURE(value);
        const Run r = run(dir, quote(tool(t.tool)) + " " + t.prefix + " " + option + " " + quote(std::string(value)) +
                                   " --out out");
        CHECK(r.code == 2);
        CHECK(one_line(r.err));
        CHECK(r.err.find(option) != std::string::npos);
      }
    }
  }
  CHECK(!fs::exists(dir / "out"));
}

TEST_CASE("tools: --seed -1 is rejected, not wrapped to 2^64 - 1; the largest seed is taken") {
  TempDir dir;
  const Run r = run(dir, quote(tool("reference_scene")) + " --seed -1 --out out");
  CHECK(r.code == 2);
  CHECK(one_line(r.err));
  CHECK(r.err.find("--seed") != std::string::npos);
  CHECK(!fs::exists(dir / "out"));
  const Run max = run(dir, quote(tool("reference_scene")) + " --seed 18446744073709551615 --out out");
  INFO(max.err);
  CHECK(max.code == 0);
}

TEST_CASE("tools: impossible device choices and lenses are usage errors (exit 2, one line)") {
  TempDir dir;
  spit(dir / "cube.obj", kCubeObj);
  spit(dir / "rays.txt", kCubeRays);
  for (const std::string& cmd :
       {quote(tool("raycast")) + " cube.obj rays.txt --device 99", quote(tool("raycast")) + " cube.obj rays.txt --device-kind foo",
        quote(tool("sensorcl-bench")) + " lockstep --device-kind foo --out out",
        quote(tool("camera_lens")) + " --width 100 --height 8000 --out out",
        quote(tool("camera_lens")) + " --hfov 3.0 --width 1000 --height 1000 --out out"}) {
    CAPTURE(cmd);
    const Run r = run(dir, cmd);
    CHECK(r.code == 2);
    CHECK(one_line(r.err));
  }
  CHECK(!fs::exists(dir / "out"));
}
