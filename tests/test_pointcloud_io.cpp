// PCD (PCL's v0.7 layout, ASCII and binary) and PLY point-cloud writers and
// readers: round trips, the exact bytes written, files in other tools'
// layouts written by hand here, and malformed files.
#include <doctest/doctest.h>

#include <bit>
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
  pts.push_back({1.0f, -2.5f, 0.125f, 1.0f, 0, 0.0f, 0, 0, 0});
  pts.push_back({0.1f, 1.0f / 3.0f, -std::nextafter(7.0f, 8.0f), 0.55555556f, 31, 0.0999999f, 1, 7, 12});
  pts.push_back({std::numeric_limits<float>::denorm_min(), -1e-30f, 3.4e38f, 0.0f, 65535, 1e-7f, 255, kNoLidarId,
                 kNoLidarId});
  for (uint32_t i = 0; i < 50; ++i) {
    const float a = 0.01745329f * float(i) * 7.3f;
    pts.push_back({49.87f * std::cos(a), 49.87f * std::sin(a), -1.234567f + 0.001f * float(i), 0.01f * float(i),
                   i % 32, 0.1f * float(i) / 50.0f, i % 2, 1000 + i, i % 5});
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
    CHECK(a[i].instance == b[i].instance);
    CHECK(a[i].class_id == b[i].class_id);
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
          "FIELDS x y z intensity ring time return instance class",
          "SIZE 4 4 4 4 2 4 1 4 4",
          "TYPE F F F F U F U U U",
          "COUNT 1 1 1 1 1 1 1 1 1",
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
                 -std::numeric_limits<float>::infinity(), 0.5f, 3, 0.05f, 0, 2, 3});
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
    REQUIRE(fields.size() == 9);
    CHECK(sizes.size() == 9);
    CHECK(types.size() == 9);
    CHECK(counts.size() == 9);
    size_t record = 0;
    for (size_t i = 0; i < 9; ++i) {
      CAPTURE(fields[i]);
      CHECK((types[i] == "F" || types[i] == "U" || types[i] == "I"));
      if (types[i] == "F") CHECK(sizes[i] == "4");
      CHECK(counts[i] == "1");
      record += std::stoul(sizes[i]);
    }
    CHECK(record == kPointRecordBytes);
    CHECK(kPointRecordBytes == 31);
    if (!binary) {
      // Every data line has exactly 9 values, and there are POINTS of them.
      std::istringstream in(text);
      std::string line;
      for (size_t i = 0; i < expected.size(); ++i) std::getline(in, line);
      size_t n = 0;
      while (std::getline(in, line)) {
        CHECK(words("v " + line).size() == 9);
        ++n;
      }
      CHECK(n == pts.size());
    }
  }
}

TEST_CASE("pointcloud io: binary PCD is the header plus packed little-endian 31-byte records") {
  test::TempDir dir("pcio");
  const auto pts = sample_points();
  write_pcd(dir / "b.pcd", pts, true);
  const std::string text = slurp(dir / "b.pcd");
  const size_t header = header_bytes(pcl_header(pts.size(), "binary"));
  REQUIRE(text.size() == header + pts.size() * 31);
  // Record 2 by hand: x (denorm_min) at 0, ring 65535 at 16, time at 18, return 255 at 22,
  // instance and class (no ids: 0xFFFFFFFF) at 23 and 27.
  const unsigned char* r = reinterpret_cast<const unsigned char*>(text.data() + header + 2 * 31);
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
  for (int i = 23; i < 31; ++i) CHECK(r[i] == 0xFF);
  // Record 1: ring 31 little-endian, return 1, instance 7, class 12.
  const unsigned char* r1 = reinterpret_cast<const unsigned char*>(text.data() + header + 31);
  CHECK(r1[16] == 31);
  CHECK(r1[17] == 0);
  CHECK(r1[22] == 1);
  const unsigned char ids[8] = {7, 0, 0, 0, 12, 0, 0, 0};
  CHECK(std::memcmp(r1 + 23, ids, 8) == 0);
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
  CHECK(text.size() == data + pts.size() * 31);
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
                                             "property uint instance",
                                             "property uint class",
                                             "end_header"};
  CHECK(lines == expected);
  // The PLY body is the same packed records as the binary PCD's.
  write_pcd(dir / "b.pcd", pts, true);
  const std::string pcd = slurp(dir / "b.pcd");
  CHECK(text.substr(data) == pcd.substr(pcd.size() - pts.size() * 31));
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
  CHECK(pts[3].instance == kNoLidarId);  // SensorCL's 7-field layout of before 0.2: no ids
  CHECK(pts[3].class_id == kNoLidarId);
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
  // SensorCL's layout before 0.2 (7 fields, 23 bytes).
  const std::string layout = "FIELDS x y z intensity ring time return\nSIZE 4 4 4 4 2 4 1\nTYPE F F F F U F U\n"
                             "COUNT 1 1 1 1 1 1 1\n";
  const std::string one = "WIDTH 1\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\n";
  fails("noxyz.pcd", top + "FIELDS x y intensity\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n" + one + "DATA ascii\n1 2 3\n",
        "no x, y and z");
  fails("size.pcd",
        top + "FIELDS x y z intensity ring time return\nSIZE 4 4 4 4 3 4 1\nTYPE F F F F U F U\n" + one +
            "DATA ascii\n1 2 3 4 5 6 7\n",
        "size 3");
  fails("floatsize.pcd", top + "FIELDS x y z\nSIZE 4 4 2\nTYPE F F F\n" + one + "DATA ascii\n1 2 3\n", "size 2");
  fails("type.pcd",
        top + "FIELDS x y z intensity ring time return\nSIZE 4 4 4 4 2 4 1\nTYPE F F F F X F U\n" + one +
            "DATA ascii\n1 2 3 4 5 6 7\n",
        "TYPE");
  fails("entries.pcd", top + "FIELDS x y z\nSIZE 4 4 4\nTYPE F F\n" + one + "DATA ascii\n1 2 3\n", "entries");
  fails("twice.pcd", top + "FIELDS x y z x\nSIZE 4 4 4 4\nTYPE F F F F\n" + one + "DATA ascii\n1 2 3 4\n", "twice");
  fails("count.pcd", top + "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 2 1\n" + one + "DATA ascii\n1 2 3 4\n",
        "COUNT 1");
  fails("zerocount.pcd", top + "FIELDS x y z w\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 0\n" + one + "DATA ascii\n1 2 3\n",
        "count of 0");
  fails("hugecount.pcd",
        top + "FIELDS x y z w\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 99999999999\n" + one + "DATA binary\n",
        "count of");
  fails("nofields.pcd", top + one + "DATA ascii\n", "no FIELDS");
  fails("compressed.pcd", top + layout + one + "DATA binary_compressed\n", "binary_compressed");
  fails("version.pcd", "VERSION 0.5\n" + layout + one + "DATA ascii\n1 2 3 4 5 6 7\n", "VERSION");
  fails("noheader.pcd", top + layout + "WIDTH 1\nHEIGHT 1\n", "DATA");
  fails("mismatch.pcd", top + layout + "WIDTH 2\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3 4 5 6 7\n", "POINTS");
  fails("short.pcd", top + layout + one + "DATA binary\n" + std::string(22, '\0'), "bytes");
  fails("long.pcd", top + layout + one + "DATA binary\n" + std::string(24, '\0'), "bytes");
  fails("fewlines.pcd", top + layout + "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3 4 5 6 7\n", "data lines");
  fails("manylines.pcd", top + layout + one + "DATA ascii\n1 2 3 4 5 6 7\n1 2 3 4 5 6 7\n", "more data lines");
  fails("columns.pcd", top + layout + one + "DATA ascii\n1 2 3 4 5 6\n", "needs 7 values");
  fails("extra.pcd", top + layout + one + "DATA ascii\n1 2 3 4 5 6 7 8\n", "has more");
  fails("float.pcd", top + layout + one + "DATA ascii\n1 2 x 4 5 6 7\n", "not a float");
  fails("ring.pcd", top + layout + one + "DATA ascii\n1 2 3 4 65536 6 7\n", "2 bytes");  // U 2
  fails("ret.pcd", top + layout + one + "DATA ascii\n1 2 3 4 5 6 256\n", "1 bytes");      // U 1
  fails("neg.pcd", top + layout + one + "DATA ascii\n1 2 3 4 -1 6 7\n", "unsigned integer");
  fails("fraction.pcd", top + "FIELDS x y z ring\nSIZE 4 4 4 4\nTYPE F F F F\n" + one + "DATA ascii\n1 2 3 2.5\n",
        "not an integer");
  fails("negid.pcd", top + "FIELDS x y z class\nSIZE 4 4 4 4\nTYPE F F F I\n" + one + "DATA ascii\n1 2 3 -2\n",
        "not an integer");
  fails("huge.pcd", top + "FIELDS x y z\nSIZE 8 4 4\nTYPE F F F\n" + one + "DATA ascii\n1e300 2 3\n", "range of a float");
  fails("width.pcd", top + layout + "WIDTH many\nHEIGHT 1\nPOINTS 1\nDATA ascii\n", "WIDTH");
  fails("key.pcd", top + layout + one + "COLOR red\nDATA ascii\n", "COLOR");

  CHECK_THROWS_AS(read_pcd(dir / "missing.pcd"), Error);
  const auto nowhere = dir / "no" / "such" / "dir" / "x.pcd";
  CHECK_THROWS_AS(write_pcd(nowhere, sample_points(), true), Error);
  CHECK_THROWS_AS(write_pcd(nowhere, sample_points(), false), Error);
  CHECK_THROWS_AS(write_ply_points(dir / "no" / "x.ply", sample_points()), Error);
  // Values the file types cannot hold are refused, not truncated.
  std::vector<LidarPoint> big_ring = {{1, 2, 3, 1, 65536, 0, 0, 0, 0}};
  std::vector<LidarPoint> big_return = {{1, 2, 3, 1, 0, 0, 256, 0, 0}};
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

namespace {

// Little-endian bytes of `v`, for records written by hand.
template <class T>
std::string le(T v) {
  static_assert(std::endian::native == std::endian::little, "the hand-written records assume a little-endian host");
  return std::string(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string pcd_head(const std::string& fields, const std::string& sizes, const std::string& types, size_t n,
                     const std::string& data, const std::string& counts = "") {
  const std::string s = std::to_string(n);
  return "# written by another tool\nVERSION 0.7\nFIELDS " + fields + "\nSIZE " + sizes + "\nTYPE " + types + "\n" +
         (counts.empty() ? "" : "COUNT " + counts + "\n") + "WIDTH " + s + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         s + "\nDATA " + data + "\n";
}

// The fields a file did not have hold their defaults.
void check_defaults(const LidarPoint& q, bool intensity, bool ring_and_time) {
  if (!intensity) CHECK(q.intensity == 0.0f);
  if (!ring_and_time) {
    CHECK(q.ring == 0);
    CHECK(q.time == 0.0f);
  }
  CHECK(q.return_index == 0);
  CHECK(q.instance == kNoLidarId);
  CHECK(q.class_id == kNoLidarId);
}

}  // namespace

TEST_CASE("pointcloud io: PCD reads other tools' layouts: x y z, x y z intensity, Velodyne/Ouster-style, any order") {
  test::TempDir dir("pcio-foreign");
  SUBCASE("x y z, ascii and binary") {
    spit(dir / "a.pcd", pcd_head("x y z", "4 4 4", "F F F", 2, "ascii") + "1 2 3\n-4.5 5e-3 nan\n");
    spit(dir / "b.pcd", pcd_head("x y z", "4 4 4", "F F F", 2, "binary") + le(1.0f) + le(2.0f) + le(3.0f) + le(-4.5f) +
                            le(5e-3f) + le(std::numeric_limits<float>::quiet_NaN()));
    for (const char* name : {"a.pcd", "b.pcd"}) {
      CAPTURE(name);
      const auto pts = read_pcd(dir / name);
      REQUIRE(pts.size() == 2);
      CHECK(pts[0].x == 1.0f);
      CHECK(pts[0].z == 3.0f);
      CHECK(pts[1].x == -4.5f);
      CHECK(pts[1].y == 5e-3f);
      CHECK(std::isnan(pts[1].z));
      for (const auto& q : pts) check_defaults(q, false, false);
    }
  }
  SUBCASE("x y z intensity (F 4)") {
    spit(dir / "i.pcd", pcd_head("x y z intensity", "4 4 4 4", "F F F F", 1, "binary") + le(7.0f) + le(8.0f) +
                            le(9.0f) + le(0.25f));
    const auto pts = read_pcd(dir / "i.pcd");
    REQUIRE(pts.size() == 1);
    CHECK(pts[0].intensity == 0.25f);
    check_defaults(pts[0], true, false);
  }
  SUBCASE("Velodyne-style x y z intensity ring time (ring U 2, time F 4), binary and ascii") {
    std::string records;
    for (uint16_t i = 0; i < 4; ++i)
      records += le(float(i)) + le(-float(i)) + le(0.5f * i) + le(10.0f * i) + le(uint16_t(31 - i)) + le(1e-3f * i);
    spit(dir / "v.pcd", pcd_head("x y z intensity ring time", "4 4 4 4 2 4", "F F F F U F", 4, "binary") + records);
    spit(dir / "va.pcd", pcd_head("x y z intensity ring time", "4 4 4 4 2 4", "F F F F U F", 4, "ascii") +
                             "0 -0 0 0 31 0\n1 -1 0.5 10 30 0.001\n2 -2 1 20 29 0.002\n3 -3 1.5 30 28 0.003\n");
    for (const char* name : {"v.pcd", "va.pcd"}) {
      CAPTURE(name);
      const auto pts = read_pcd(dir / name);
      REQUIRE(pts.size() == 4);
      for (uint32_t i = 0; i < 4; ++i) {
        CHECK(pts[i].x == float(i));
        CHECK(pts[i].z == 0.5f * float(i));
        CHECK(pts[i].intensity == 10.0f * float(i));
        CHECK(pts[i].ring == 31 - i);
        CHECK(pts[i].time == 1e-3f * float(i));
        check_defaults(pts[i], true, true);
      }
    }
  }
  SUBCASE("any order; unknown fields (rgb, padding of COUNT 3) skipped; F 8, I and U of every size converted") {
    // ring as I 4, x as F 8, intensity as U 1 (Ouster's reflectivity style), class as I 4 with -1.
    const std::string fields = "ring rgb x _ intensity z y class instance return";
    const std::string sizes = "4 4 8 1 1 4 4 4 8 2";
    const std::string types = "I F F U U F F I U U";
    const std::string counts = "1 1 1 3 1 1 1 1 1 1";
    const std::string rec = le(int32_t(5)) + le(1.5f) + le(2.25) + std::string("\x01\x02\x03", 3) + le(uint8_t(200)) +
                            le(-3.0f) + le(4.0f) + le(int32_t(-1)) + le(uint64_t(42)) + le(uint16_t(1));
    spit(dir / "o.pcd", pcd_head(fields, sizes, types, 1, "binary", counts) + rec);
    spit(dir / "oa.pcd", pcd_head(fields, sizes, types, 1, "ascii", counts) + "5 1.5 2.25 1 2 3 200 -3 4 -1 42 1\n");
    for (const char* name : {"o.pcd", "oa.pcd"}) {
      CAPTURE(name);
      const auto pts = read_pcd(dir / name);
      REQUIRE(pts.size() == 1);
      CHECK(pts[0].x == 2.25f);
      CHECK(pts[0].y == 4.0f);
      CHECK(pts[0].z == -3.0f);
      CHECK(pts[0].intensity == 200.0f);
      CHECK(pts[0].ring == 5);
      CHECK(pts[0].time == 0.0f);  // missing: default
      CHECK(pts[0].return_index == 1);
      CHECK(pts[0].instance == 42);
      CHECK(pts[0].class_id == kNoLidarId);  // -1
    }
  }
  SUBCASE("SensorCL's 7-field binary layout of before 0.2") {
    spit(dir / "old.pcd", pcd_head("x y z intensity ring time return", "4 4 4 4 2 4 1", "F F F F U F U", 1, "binary",
                                   "1 1 1 1 1 1 1") +
                              le(1.0f) + le(2.0f) + le(3.0f) + le(0.5f) + le(uint16_t(9)) + le(0.05f) + le(uint8_t(1)));
    const auto pts = read_pcd(dir / "old.pcd");
    REQUIRE(pts.size() == 1);
    CHECK(pts[0].ring == 9);
    CHECK(pts[0].time == 0.05f);
    CHECK(pts[0].return_index == 1);
    CHECK(pts[0].instance == kNoLidarId);
  }
}

TEST_CASE("pointcloud io: PLY round trip is exact; ascii and big-endian PLY, faces after the vertices, read too") {
  test::TempDir dir("pcio-ply");
  auto pts = sample_points();
  pts.push_back({std::numeric_limits<float>::quiet_NaN(), 1, 2, 0, 0, 0, 0, 5, 6});
  write_ply_points(dir / "p.ply", pts);
  check_equal(read_ply_points(dir / "p.ply"), pts);
  write_ply_points(dir / "e.ply", {});
  CHECK(read_ply_points(dir / "e.ply").empty());

  const std::string ascii =
      "ply\r\nformat ascii 1.0\ncomment by hand\nobj_info none\nelement vertex 2\nproperty float x\n"
      "property float y\nproperty float z\nproperty uchar red\nproperty uint8 ring\nproperty double time\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "1 2 3 255 4 0.5\n\n-1 -2 -3 0 5 0.25\n3 0 1 1\n";
  spit(dir / "a.ply", ascii);
  const auto a = read_ply_points(dir / "a.ply");
  REQUIRE(a.size() == 2);
  CHECK(a[0].x == 1.0f);
  CHECK(a[0].ring == 4);
  CHECK(a[0].time == 0.5f);
  CHECK(a[1].z == -3.0f);
  CHECK(a[1].ring == 5);
  check_defaults(a[1], false, true);

  auto be = [](auto v) {
    std::string s = le(v);
    return std::string(s.rbegin(), s.rend());
  };
  spit(dir / "b.ply", "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float32 x\nproperty float32 y\n"
                      "property float32 z\nproperty int16 class\nproperty float intensity\nend_header\n" +
                          be(1.5f) + be(-2.5f) + be(3.5f) + be(int16_t(300)) + be(0.75f));
  const auto b = read_ply_points(dir / "b.ply");
  REQUIRE(b.size() == 1);
  CHECK(b[0].x == 1.5f);
  CHECK(b[0].y == -2.5f);
  CHECK(b[0].z == 3.5f);
  CHECK(b[0].class_id == 300);
  CHECK(b[0].intensity == 0.75f);
  CHECK(b[0].instance == kNoLidarId);
}

TEST_CASE("pointcloud io: malformed PLY files throw sensorcl::Error naming the file") {
  test::TempDir dir("pcio-plybad");
  auto fails = [&](const std::string& name, const std::string& text, const std::string& reason) {
    CAPTURE(name);
    spit(dir / name, text);
    try {
      read_ply_points(dir / name);
      FAIL("no error for " << name);
    } catch (const Error& e) {
      CHECK(std::string(e.where()).find(name) != std::string::npos);
      CHECK_MESSAGE(std::string(e.reason()).find(reason) != std::string::npos, e.what());
    }
  };
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  const std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 1\n" + xyz + "end_header\n";
  fails("magic.ply", "plx\n", "not a PLY");
  fails("noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz, "end_header");
  fails("format.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 0\n" + xyz + "end_header\n", "format");
  fails("version.ply", "ply\nformat ascii 2.0\nelement vertex 0\n" + xyz + "end_header\n", "format");
  fails("novertex.ply", "ply\nformat ascii 1.0\nend_header\n", "no vertex");
  fails("noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", "no x, y and z");
  fails("list.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar int idx\n" + xyz + "end_header\n",
        "list");
  fails("type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n", "property");
  fails("count.ply", "ply\nformat ascii 1.0\nelement vertex many\n" + xyz + "end_header\n", "element");
  fails("order.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nelement vertex 1\n" + xyz +
                         "end_header\n3 0 0 0\n1 2 3\n",
        "come first");
  fails("key.ply", "ply\nformat ascii 1.0\nelement vertex 0\n" + xyz + "colour red\nend_header\n", "colour");
  fails("short.ply", bin + std::string(11, '\0'), "bytes");
  fails("long.ply", bin + std::string(13, '\0'), "bytes");
  fails("lines.ply", "ply\nformat ascii 1.0\nelement vertex 2\n" + xyz + "end_header\n1 2 3\n", "data lines");
  fails("values.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "end_header\n1 2\n", "needs 3 values");
  fails("float.ply", "ply\nformat ascii 1.0\nelement vertex 1\n" + xyz + "end_header\n1 2 z\n", "not a float");
  CHECK_THROWS_AS(read_ply_points(dir / "missing.ply"), Error);
}
