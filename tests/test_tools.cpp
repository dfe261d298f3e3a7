// The command-line tools (build/bin/raycast, build/bin/quickstart) run as a
// user would run them: real processes, real files in a temporary directory,
// exit codes and messages checked.
#include <doctest/doctest.h>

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
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

fs::path tool(const std::string& name) { return fs::path(SENSORCL_BIN_DIR) / name; }

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
std::string quote(const fs::path& p) { return quote(p.string()); }

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void spit(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  REQUIRE(out.good());
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// A fresh directory under the system temp dir, removed with everything in it.
struct TempDir {
  fs::path path;
  TempDir() {
    static int counter = 0;
    path = fs::temp_directory_path() /
           ("sensorcl-tools-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path operator/(const std::string& name) const { return path / name; }
};

struct Run {
  int code = -1;  // exit status, or -1 when the process did not exit normally
  std::string out, err;
};

// Runs `args` (already quoted) in `dir`, capturing stdout and stderr.
Run run(const TempDir& dir, const std::string& args) {
  const fs::path out = dir / "_stdout", err = dir / "_stderr";
  const std::string command =
      "cd " + quote(dir.path) + " && " + args + " >" + quote(out) + " 2>" + quote(err) + " </dev/null";
  const int status = std::system(command.c_str());
  Run r;
  if (status != -1 && WIFEXITED(status)) r.code = WEXITSTATUS(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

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

std::map<std::string, std::string> read_stats(const fs::path& path) {
  std::map<std::string, std::string> stats;
  for (const auto& line : lines_of(slurp(path))) {
    const auto colon = line.find(": ");
    if (colon != std::string::npos) stats[line.substr(0, colon)] = line.substr(colon + 2);
  }
  return stats;
}

uint32_t big_endian32(const std::string& s, size_t at) {
  uint32_t v = 0;
  for (size_t k = 0; k < 4; ++k) v = (v << 8) | static_cast<uint8_t>(s[at + k]);
  return v;
}

// Checks the 8-bit depth image's header (PNG or binary PGM) against the size;
// returns the PGM pixels (empty for PNG, whose data is compressed).
std::string check_gray_image(const fs::path& path, int width, int height) {
  const std::string data = slurp(path);
  CAPTURE(path);
  REQUIRE(data.size() > 8);
  if (path.extension() == ".png") {
    REQUIRE(data.size() > 33);
    CHECK(data.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
    CHECK(data.substr(12, 4) == "IHDR");
    CHECK(big_endian32(data, 16) == static_cast<uint32_t>(width));
    CHECK(big_endian32(data, 20) == static_cast<uint32_t>(height));
    CHECK(static_cast<int>(data[24]) == 8);  // bit depth
    CHECK(static_cast<int>(data[25]) == 0);  // grayscale
    CHECK(data.find("IEND") != std::string::npos);
    return {};
  }
  REQUIRE(path.extension() == ".pgm");
  std::istringstream in(data);
  std::string magic;
  int w = 0, h = 0, maxval = 0;
  in >> magic >> w >> h >> maxval;
  CHECK(magic == "P5");
  CHECK(w == width);
  CHECK(h == height);
  CHECK(maxval == 255);
  in.get();  // the single whitespace after maxval
  const std::string pixels = data.substr(static_cast<size_t>(in.tellg()));
  CHECK(pixels.size() == static_cast<size_t>(width) * height);
  return pixels;
}

// Reads a little-endian grayscale PFM into top-to-bottom rows.
std::vector<float> read_pfm(const fs::path& path, int width, int height) {
  const std::string data = slurp(path);
  std::istringstream in(data);
  std::string magic;
  int w = 0, h = 0;
  double scale = 0;
  in >> magic >> w >> h >> scale;
  REQUIRE(magic == "Pf");
  REQUIRE(w == width);
  REQUIRE(h == height);
  REQUIRE(scale < 0);  // little-endian
  in.get();
  const size_t at = static_cast<size_t>(in.tellg());
  REQUIRE(data.size() - at == static_cast<size_t>(width) * height * sizeof(float));
  std::vector<float> values(static_cast<size_t>(width) * height);
  for (int row = 0; row < height; ++row)  // stored bottom to top
    std::memcpy(values.data() + static_cast<size_t>(height - 1 - row) * width,
                data.data() + at + static_cast<size_t>(row) * width * sizeof(float), width * sizeof(float));
  return values;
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

TEST_CASE("tools: quickstart writes a depth image and stats with a plausible hit fraction") {
  TempDir dir;
  const int width = 64, height = 36;
  const Run r = run(dir, quote(tool("quickstart")) + " --width 64 --height 36 --out " + quote(dir / "qs/out"));
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(lines_of(r.out).size() == 3);

  const fs::path out = dir / "qs/out";
  REQUIRE(fs::exists(out / "stats.txt"));
  auto stats = read_stats(out / "stats.txt");
  CHECK(stats["image"] == "64 x 36");
  CHECK(stats["rays"] == std::to_string(width * height));
  const double fraction = std::stod(stats.at("hit_fraction"));
  CHECK(fraction >= 0.3);
  CHECK(fraction <= 1.0);
  const long hits = std::stol(stats.at("hits")), terrain = std::stol(stats.at("hits_terrain")),
             trees = std::stol(stats.at("hits_tree"));
  CHECK(hits == terrain + trees);  // the reference scene has only these two classes
  CHECK(terrain > 0);
  CHECK(fraction == doctest::Approx(static_cast<double>(hits) / (width * height)).epsilon(1e-5));
  CHECK(std::stod(stats.at("mrays_per_s")) > 0);
  CHECK(stats.count("depth_scale_m"));
  CHECK(!fs::exists(out / "reference_scene.ply"));  // only with --write-ply

  // The 8-bit image, named by the stats file.
  const std::string image = stats.at("depth_image");
  CHECK((image == "depth.png" || image == "depth.pgm"));
  const std::string pixels = check_gray_image(out / image, width, height);

  // The float depth agrees with the stats; the bottom row looks down at the
  // ground a few metres away, so every pixel there is a hit.
  const std::vector<float> range = read_pfm(out / "depth.pfm", width, height);
  long finite = 0;
  double lo = INFINITY, hi = 0;
  for (float v : range)
    if (std::isfinite(v)) {
      ++finite;
      lo = std::min<double>(lo, v);
      hi = std::max<double>(hi, v);
    }
  CHECK(finite == hits);
  CHECK(lo == doctest::Approx(std::stod(stats.at("range_min_m"))).epsilon(1e-3));
  CHECK(hi == doctest::Approx(std::stod(stats.at("range_max_m"))).epsilon(1e-3));
  CHECK(hi < 300.0);  // the terrain is 200 m across
  for (int x = 0; x < width; ++x) {
    CAPTURE(x);
    const float v = range[static_cast<size_t>(height - 1) * width + x];
    CHECK(std::isfinite(v));
    CHECK(v < 10.0f);  // 2 m up, ~29 degrees down: ground at ~4 m unless a tree is nearer
  }
  // PGM pixels: misses black, hits not, nearer is brighter.
  if (!pixels.empty()) {
    size_t nearest = 0, farthest = 0;
    for (size_t i = 0; i < range.size(); ++i) {
      const auto g = static_cast<uint8_t>(pixels[i]);
      CHECK((g == 0) == !std::isfinite(range[i]));
      if (std::isfinite(range[i])) {
        if (range[i] < range[nearest] || !std::isfinite(range[nearest])) nearest = i;
        if (range[i] > range[farthest] || !std::isfinite(range[farthest])) farthest = i;
      }
    }
    CHECK(static_cast<uint8_t>(pixels[nearest]) > static_cast<uint8_t>(pixels[farthest]));
    // Every hit follows the mapping the stats file states.
    const double scale = std::stod(stats.at("depth_scale_m"));
    REQUIRE(scale >= hi);
    for (size_t i = 0; i < range.size(); ++i)
      if (std::isfinite(range[i])) {
        CAPTURE(i);
        const double g = 1 + 254 * (1 - range[i] / scale);
        if (std::abs(g - std::floor(g) - 0.5) < 1e-3) continue;  // float vs double rounding may differ
        CHECK(static_cast<uint8_t>(pixels[i]) == std::lround(g));
      }
  }
}

TEST_CASE("tools: quickstart --seed changes the scene, --write-ply writes it") {
  TempDir dir;
  const Run a = run(dir, quote(tool("quickstart")) + " --width 32 --height 18 --seed 1 --out a");
  const Run b = run(dir, quote(tool("quickstart")) + " --width 32 --height 18 --seed 7 --out b --write-ply");
  INFO(a.err);
  INFO(b.err);
  REQUIRE(a.code == 0);
  REQUIRE(b.code == 0);
  CHECK(read_stats(dir / "a/stats.txt")["seed"] == "1");
  CHECK(read_stats(dir / "b/stats.txt")["seed"] == "7");
  CHECK(slurp(dir / "a/depth.pfm") != slurp(dir / "b/depth.pfm"));
  CHECK(!fs::exists(dir / "a/reference_scene.ply"));
  REQUIRE(fs::exists(dir / "b/reference_scene.ply"));
  CHECK(slurp(dir / "b/reference_scene.ply").rfind("ply", 0) == 0);
  CHECK(fs::file_size(dir / "b/reference_scene.ply") > 1000000);  // ~170k terrain triangles
}
