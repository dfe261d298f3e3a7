// PCD (PCL's v0.7 layout, ASCII and binary) and PLY point-cloud writers, and
// the PCD reader used by tests and tools.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/sensors/pointcloud_io.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void spit(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

// Awkward values on purpose: ones that need all 9 digits, denormals, huge and
// negative numbers, the largest ring and return index the file types hold.
std::vector<LidarPoint> sample_points() {
  std::vector<LidarPoint> pts;
  pts.push_back({1.0f, -2.5f, 0.125f, 1.0f, 0, 0.0f, 0});
  pts.push_back({0.1f, 1.0f / 3.0f, -std::nextafter(7.0f, 8.0f), 0.55555556f, 31, 0.0999999f, 1});
  pts.push_back({std::numeric_limits<float>::denorm_min(), -1e-30f, 3.4e38f, 0.0f, 65535, 1e-7f, 255});
  for (uint32_t i = 0; i < 50; ++i) {
    const float a = 0.01745329f * float(i) * 7.3f;
    pts.push_back({49.87f * std::cos(a), 49.87f * std::sin(a), -1.234567f + 0.001f * float(i), 0.01f * float(i),
                   i % 32, 0.1f * float(i) / 50.0f, i % 2});
  }
  return pts;
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void check_equal(const std::vector<LidarPoint>& a, const std::vector<LidarPoint>& b) {
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CAPTURE(i);
    CHECK(same_bits(a[i].x, b[i].x));
    CHECK(same_bits(a[i].y, b[i].y));
    CHECK(same_bits(a[i].z, b[i].z));
    CHECK(same_bits(a[i].intensity, b[i].intensity));
    CHECK(a[i].ring == b[i].ring);
    CHECK(same_bits(a[i].time, b[i].time));
    CHECK(a[i].return_index == b[i].return_index);
  }
}

std::vector<std::string> lines_of(const std::string& text, size_t count) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; out.size() < count && std::getline(in, line);) out.push_back(line);
  return out;
}

std::vector<std::string> pcl_header(size_t n, const char* data) {
  const std::string s = std::to_string(n);
  return {"# .PCD v0.7 - Point Cloud Data file format",
          "VERSION 0.7",
          "FIELDS x y z intensity ring time return",
          "SIZE 4 4 4 4 2 4 1",
          "TYPE F F F F U F U",
          "COUNT 1 1 1 1 1 1 1",
          "WIDTH " + s,
          "HEIGHT 1",
          "VIEWPOINT 0 0 0 1 0 0 0",
          "POINTS " + s,
          std::string("DATA ") + data};
}

size_t header_bytes(const std::vector<std::string>& lines) {
  size_t n = 0;
  for (const auto& l : lines) n += l.size() + 1;
  return n;
}

}  // namespace

TEST_CASE("pointcloud io: ASCII PCD round trip is exact") {
  test::TempDir dir("pcio");
  const auto pts = sample_points();
  write_pcd(dir / "a.pcd", pts, false);
  check_equal(read_pcd(dir / "a.pcd"), pts);
  // Same points, same bytes.
  write_pcd(dir / "b.pcd", pts, false);
  CHECK(slurp(dir / "a.pcd") == slurp(dir / "b.pcd"));
}

TEST_CASE("pointcloud io: binary PCD round trip is exact, NaN and infinities included") {
  test::TempDir dir("pcio");
  auto pts = sample_points();
  pts.push_back({std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                 -std::numeric_limits<float>::infinity(), 0.5f, 3, 0.05f, 0});
  write_pcd(dir / "b.pcd", pts, true);
  const auto back = read_pcd(dir / "b.pcd");
  check_equal(back, pts);
  // The ASCII form keeps them too ("nan", "inf", "-inf" as PCL writes them).
  write_pcd(dir / "a.pcd", pts, false);
  const auto ascii = read_pcd(dir / "a.pcd");
  REQUIRE(ascii.size() == pts.size());
  CHECK(std::isnan(ascii.back().x));
  CHECK(ascii.back().y == std::numeric_limits<float>::infinity());
  CHECK(ascii.back().z == -std::numeric_limits<float>::infinity());
  check_equal({ascii.begin(), ascii.end() - 1}, {pts.begin(), pts.end() - 1});
}

TEST_CASE("pointcloud io: empty clouds write and read back") {
  test::TempDir dir("pcio");
  for (bool binary : {false, true}) {
    write_pcd(dir / "e.pcd", {}, binary);
    CHECK(read_pcd(dir / "e.pcd").empty());
    const std::string text = slurp(dir / "e.pcd");
    CHECK(lines_of(text, 11) == pcl_header(0, binary ? "binary" : "ascii"));
    CHECK(text.size() == header_bytes(pcl_header(0, "")) + (binary ? 6 : 5));
  }
}

TEST_CASE("pointcloud io: the PCD header is PCL's v0.7 layout, line by line") {
  test::TempDir dir("pcio");
  const auto pts = sample_points();
  for (bool binary : {false, true}) {
    CAPTURE(binary);
    write_pcd(dir / "h.pcd", pts, binary);
    const std::string text = slurp(dir / "h.pcd");
    const auto expected = pcl_header(pts.size(), binary ? "binary" : "ascii");
    const auto lines = lines_of(text, expected.size());
    REQUIRE(lines.size() == expected.size());
    for (size_t i = 0; i < expected.size(); ++i) {
      CAPTURE(i);
      CHECK(lines[i] == expected[i]);
    }
    // Each declared field has a SIZE, TYPE and COUNT; sizes agree with the types.
    const auto words = [](const std::string& line) {
      std::istringstream s(line);
      std::vector<std::string> w;
      for (std::string x; s >> x;) w.push_back(x);
      return std::vector<std::string>(w.begin() + 1, w.end());
    };
    const auto fields = words(lines[2]), sizes = words(lines[3]), types = words(lines[4]), counts = words(lines[5]);
    REQUIRE(fields.size() == 7);
    CHECK(sizes.size() == 7);
    CHECK(types.size() == 7);
    CHECK(counts.size() == 7);
    size_t record = 0;
    for (size_t i = 0; i < 7; ++i) {
      CAPTURE(fields[i]);
      CHECK((types[i] == "F" || types[i] == "U" || types[i] == "I"));
      if (types[i] == "F") CHECK(sizes[i] == "4");
      CHECK(counts[i] == "1");
      record += std::stoul(sizes[i]);
    }
    CHECK(record == kPointRecordBytes);
    CHECK(kPointRecordBytes == 23);
    if (!binary) {
      // Every data line has exactly 7 values, and there are POINTS of them.
      std::istringstream in(text);
      std::string line;
      for (size_t i = 0; i < expected.size(); ++i) std::getline(in, line);
      size_t n = 0;
      while (std::getline(in, line)) {
        CHECK(words("v " + line).size() == 7);
        ++n;
      }
      CHECK(n == pts.size());
    }
  }
}

TEST_CASE("pointcloud io: binary PCD is the header plus packed little-endian 23-byte records") {
  test::TempDir dir("pcio");
  const auto pts = sample_points();
  write_pcd(dir / "b.pcd", pts, true);
  const std::string text = slurp(dir / "b.pcd");
  const size_t header = header_bytes(pcl_header(pts.size(), "binary"));
  REQUIRE(text.size() == header + pts.size() * 23);
  // Record 2 by hand: x (denorm_min) at 0, ring 65535 at 16, time at 18, return 255 at 22.
  const unsigned char* r = reinterpret_cast<const unsigned char*>(text.data() + header + 2 * 23);
  CHECK(r[0] == 1);
  CHECK(r[1] == 0);
  CHECK(r[2] == 0);
  CHECK(r[3] == 0);
  CHECK(r[16] == 0xFF);
  CHECK(r[17] == 0xFF);
  uint32_t bits = uint32_t(r[18]) | uint32_t(r[19]) << 8 | uint32_t(r[20]) << 16 | uint32_t(r[21]) << 24;
  float time;
  std::memcpy(&time, &bits, 4);
  CHECK(time == 1e-7f);
  CHECK(r[22] == 0xFF);
  // Record 1: ring 31 little-endian, return 1.
  const unsigned char* r1 = reinterpret_cast<const unsigned char*>(text.data() + header + 23);
  CHECK(r1[16] == 31);
  CHECK(r1[17] == 0);
  CHECK(r1[22] == 1);
}

TEST_CASE("pointcloud io: PLY is binary little-endian with the same vertex properties") {
  test::TempDir dir("pcio");
  const auto pts = sample_points();
  write_ply_points(dir / "p.ply", pts);
  const std::string text = slurp(dir / "p.ply");
  const std::string end = "end_header\n";
  const size_t header = text.find(end);
  REQUIRE(header != std::string::npos);
  const size_t data = header + end.size();
  CHECK(text.size() == data + pts.size() * 23);
  std::vector<std::string> lines;
  {
    std::istringstream in(text.substr(0, data));
    for (std::string l; std::getline(in, l);)
      if (l.rfind("comment", 0) != 0) lines.push_back(l);
  }
  const std::vector<std::string> expected = {"ply",
                                             "format binary_little_endian 1.0",
                                             "element vertex " + std::to_string(pts.size()),
                                             "property float x",
                                             "property float y",
                                             "property float z",
                                             "property float intensity",
                                             "property ushort ring",
                                             "property float time",
                                             "property uchar return",
                                             "end_header"};
  CHECK(lines == expected);
  // The PLY body is the same packed records as the binary PCD's.
  write_pcd(dir / "b.pcd", pts, true);
  const std::string pcd = slurp(dir / "b.pcd");
  CHECK(text.substr(data) == pcd.substr(pcd.size() - pts.size() * 23));
  // An empty cloud is a valid PLY with no vertices.
  write_ply_points(dir / "e.ply", {});
  const std::string empty = slurp(dir / "e.ply");
  CHECK(empty.find("element vertex 0\n") != std::string::npos);
  CHECK(empty.size() == empty.find(end) + end.size());
}

TEST_CASE("pointcloud io: the reader accepts comments, extra spaces and organized clouds") {
  test::TempDir dir("pcio");
  spit(dir / "o.pcd",
       "# made by hand\nVERSION .7\nFIELDS  x y z intensity ring time return\r\nSIZE 4 4 4 4 2 4 1\n"
       "TYPE F F F F U F U\nCOUNT 1 1 1 1 1 1 1\nWIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
       "1 2 3 0.5 0 0 0\n4 5 6 0.25 1 0.01 1\n\n-1e-3 +2 3 1 2 0.02 0\n7 8 9 nan 3 0.03 1");
  const auto pts = read_pcd(dir / "o.pcd");
  REQUIRE(pts.size() == 4);
  CHECK(pts[1].y == 5.0f);
  CHECK(pts[1].ring == 1);
  CHECK(pts[2].x == -1e-3f);
  CHECK(pts[2].y == 2.0f);
  CHECK(std::isnan(pts[3].intensity));
  CHECK(pts[3].return_index == 1);
}

TEST_CASE("pointcloud io: errors name the file") {
  test::TempDir dir("pcio");
  auto fails = [&](const std::string& name, const std::string& text, const std::string& reason) {
    CAPTURE(name);
    spit(dir / name, text);
    try {
      read_pcd(dir / name);
      FAIL("no error for " << name);
    } catch (const Error& e) {
      CHECK(std::string(e.where()).find(name) != std::string::npos);
      CHECK_MESSAGE(std::string(e.reason()).find(reason) != std::string::npos, e.what());
    }
  };
  const std::string top = "VERSION 0.7\n";
  const std::string layout = "FIELDS x y z intensity ring time return\nSIZE 4 4 4 4 2 4 1\nTYPE F F F F U F U\n"
                             "COUNT 1 1 1 1 1 1 1\n";
  const std::string one = "WIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\n";
  fails("xyz.pcd",
        top + "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n" + one + "DATA ascii\n1 2 3\n", "FIELDS");
  fails("size.pcd",
        top + "FIELDS x y z intensity ring time return\nSIZE 4 4 4 4 4 4 4\nTYPE F F F F U F U\n" + one +
            "DATA ascii\n1 2 3 4 5 6 7\n",
        "SIZE");
  fails("type.pcd",
        top + "FIELDS x y z intensity ring time return\nSIZE 4 4 4 4 2 4 1\nTYPE F F F F I F U\n" + one +
            "DATA ascii\n1 2 3 4 5 6 7\n",
        "TYPE");
  fails("compressed.pcd", top + layout + one + "DATA binary_compressed\n", "binary_compressed");
  fails("version.pcd", "VERSION 0.5\n" + layout + one + "DATA ascii\n1 2 3 4 5 6 7\n", "VERSION");
  fails("noheader.pcd", top + layout + "WIDTH 1\nHEIGHT 1\n", "DATA");
  fails("mismatch.pcd", top + layout + "WIDTH 2\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 4 5 6 7\n", "POINTS");
  fails("short.pcd", top + layout + one + "DATA binary\n" + std::string(22, '\0'), "bytes");
  fails("long.pcd", top + layout + one + "DATA binary\n" + std::string(24, '\0'), "bytes");
  fails("fewlines.pcd", top + layout + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 4 5 6 7\n", "data lines");
  fails("manylines.pcd", top + layout + one + "DATA ascii\n1 2 3 4 5 6 7\n1 2 3 4 5 6 7\n", "more data lines");
  fails("columns.pcd", top + layout + one + "DATA ascii\n1 2 3 4 5 6\n", "7 values");
  fails("float.pcd", top + layout + one + "DATA ascii\n1 2 x 4 5 6 7\n", "not a float");
  fails("ring.pcd", top + layout + one + "DATA ascii\n1 2 3 4 65536 6 7\n", "uint16");
  fails("ret.pcd", top + layout + one + "DATA ascii\n1 2 3 4 5 6 256\n", "uint8");
  fails("neg.pcd", top + layout + one + "DATA ascii\n1 2 3 4 -1 6 7\n", "uint16");
  fails("width.pcd", top + layout + "WIDTH many\nHEIGHT 1\nPOINTS 1\nDATA ascii\n", "WIDTH");
  fails("key.pcd", top + layout + one + "COLOR red\nDATA ascii\n", "COLOR");

  CHECK_THROWS_AS(read_pcd(dir / "missing.pcd"), Error);
  const auto nowhere = dir / "no" / "such" / "dir" / "x.pcd";
  CHECK_THROWS_AS(write_pcd(nowhere, sample_points(), true), Error);
  CHECK_THROWS_AS(write_pcd(nowhere, sample_points(), false), Error);
  CHECK_THROWS_AS(write_ply_points(dir / "no" / "x.ply", sample_points()), Error);
  // Values the file types cannot hold are refused, not truncated.
  std::vector<LidarPoint> big_ring = {{1, 2, 3, 1, 65536, 0, 0}};
  std::vector<LidarPoint> big_return = {{1, 2, 3, 1, 0, 0, 256}};
  CHECK_THROWS_AS(write_pcd(dir / "r.pcd", big_ring, true), Error);
  CHECK_THROWS_AS(write_pcd(dir / "r.pcd", big_ring, false), Error);
  CHECK_THROWS_AS(write_pcd(dir / "r.pcd", big_return, true), Error);
  CHECK_THROWS_AS(write_ply_points(dir / "r.ply", big_return), Error);
  try {
    write_pcd(dir / "r.pcd", big_ring, true);
  } catch (const Error& e) {
    CHECK(e.where() == (dir / "r.pcd").string());
    CHECK(e.reason().find("65535") != std::string::npos);
  }
}

TEST_CASE("pointcloud io: a PCD saved as UTF-16 is named as such") {
  test::TempDir dir("pcio-utf16");
  write_pcd(dir / "a.pcd", sample_points(), false);
  std::string wide = "\xFF\xFE";  // UTF-16LE: byte order mark, then each ASCII byte and a NUL
  for (char c : slurp(dir / "a.pcd")) wide += std::string{c, '\0'};
  std::ofstream(dir / "wide.pcd", std::ios::binary) << wide;
  try {
    read_pcd(dir / "wide.pcd");
    FAIL("a UTF-16 PCD was read");
  } catch (const Error& e) {
    CHECK(e.where() == (dir / "wide.pcd").string());
    CHECK(e.reason().find("UTF-16LE") != std::string::npos);
  }
}
