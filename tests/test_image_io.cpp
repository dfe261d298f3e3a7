// Image files: float OpenEXR round trips bit for bit, the EXR layout the
// header documents, uint32 EXR and hand-written HALF/UINT files, 8-bit PNG
// read back with libpng, typed 8- and 16-bit PNG read back by read_png and by
// an independent Python decoder, the range preview mapping, and errors that
// name the file.
#include <doctest/doctest.h>

#include "tests/support.hpp"

#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "tests/jpeg_encode.hpp"
#include "tests/process.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

using TempDir = sensorcl::test::TempDir;

// Concatenation by append: GCC 12 warns falsely (-Wrestrict) on "x" + std::to_string(i).
std::string cat(std::initializer_list<std::string> parts) {
  std::string s;
  for (const auto& p : parts) s.append(p);
  return s;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}
float from_bits(uint32_t u) {
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

// A channel whose values cover the special floats and then a deterministic
// spread of ordinary ones (no two neighbours alike, so a stride error shows).
Channel test_channel(const std::string& name, uint32_t w, uint32_t h, uint32_t components) {
  std::vector<float> values;
  const float specials[] = {std::numeric_limits<float>::infinity(),
                            -std::numeric_limits<float>::infinity(),
                            std::numeric_limits<float>::quiet_NaN(),
                            from_bits(0x7fc01234u),  // NaN with a payload
                            std::numeric_limits<float>::denorm_min(),
                            -0.0f,
                            0.0f,
                            std::numeric_limits<float>::max(),
                            std::numeric_limits<float>::lowest(),
                            1.0f / 3.0f};
  const size_t n = size_t(w) * h * components;
  for (size_t i = 0; i < n; ++i)
    values.push_back(i < std::size(specials) ? specials[i] : static_cast<float>(i) * 0.37f - 11.0f);
  return Channel(name, w, h, components, std::move(values));
}

void check_same_bits(const Channel& a, const Channel& b) {
  CHECK(a.name == b.name);
  CHECK(a.width == b.width);
  CHECK(a.height == b.height);
  CHECK(a.components == b.components);
  REQUIRE(a.type() == ElementType::Float32);
  REQUIRE(b.type() == ElementType::Float32);
  REQUIRE(a.floats().size() == b.floats().size());
  size_t differing = 0;
  for (size_t i = 0; i < a.floats().size(); ++i) differing += bits(a.floats()[i]) != bits(b.floats()[i]);
  CHECK(differing == 0);
}

// The parts of an EXR header this library's layout fixes, read directly from
// the bytes (OpenEXR file layout: magic, version, then attributes
// "name\0type\0" + int32 size + value, ended by an empty name).
struct ExrHeader {
  std::vector<std::pair<std::string, int>> channels;  // name, pixel type (2 = FLOAT)
  int compression = -1;                               // 3 = ZIP
  std::string channel_attribute;                      // "sensorclChannel"
  bool tiled = false;
};

ExrHeader parse_exr_header(const std::string& data) {
  ExrHeader h;
  REQUIRE(data.size() > 8);
  REQUIRE(std::memcmp(data.data(), "\x76\x2f\x31\x01", 4) == 0);
  h.tiled = (static_cast<uint8_t>(data[5]) & 0x02) != 0;
  size_t at = 8;
  auto read_string = [&](size_t& pos) {
    const size_t end = data.find('\0', pos);
    REQUIRE(end != std::string::npos);
    std::string s = data.substr(pos, end - pos);
    pos = end + 1;
    return s;
  };
  auto read_int = [&](size_t pos) {
    REQUIRE(pos + 4 <= data.size());
    int32_t v;
    std::memcpy(&v, data.data() + pos, 4);  // little-endian file, little-endian host
    return v;
  };
  for (;;) {
    const std::string name = read_string(at);
    if (name.empty()) break;
    const std::string type = read_string(at);
    const int size = read_int(at);
    at += 4;
    REQUIRE(at + size_t(size) <= data.size());
    if (name == "channels") {
      REQUIRE(type == "chlist");
      size_t p = at;
      for (;;) {
        const std::string ch = read_string(p);
        if (ch.empty()) break;
        h.channels.emplace_back(ch, read_int(p));
        p += 16;  // pixel type, pLinear + 3 reserved, x and y sampling
      }
    } else if (name == "compression") {
      h.compression = static_cast<uint8_t>(data[at]);
    } else if (name == "sensorclChannel") {
      REQUIRE(type == "string");
      h.channel_attribute = data.substr(at, size_t(size));
    }
    at += size_t(size);
  }
  return h;
}

std::vector<std::string> names_of(const ExrHeader& h) {
  std::vector<std::string> names;
  for (const auto& c : h.channels) {
    CHECK(c.second == 2);  // FLOAT
    names.push_back(c.first);
  }
  return names;
}

struct PngImage {
  uint32_t width = 0, height = 0, format = 0;
  std::vector<uint8_t> pixels;
};

// Reads a PNG with libpng in its own stored format (no conversion).
PngImage libpng_read(const fs::path& path) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  REQUIRE_MESSAGE(png_image_begin_read_from_file(&image, path.string().c_str()), image.message);
  PngImage out;
  out.width = image.width;
  out.height = image.height;
  out.format = image.format;
  out.pixels.resize(PNG_IMAGE_SIZE(image));
  const int ok = png_image_finish_read(&image, nullptr, out.pixels.data(), 0, nullptr);
  CHECK_MESSAGE(ok, image.message);
  png_image_free(&image);
  return out;
}

template <class F>
void check_error_names(const fs::path& path, F&& f, const std::string& reason = "") {
  try {
    f();
    FAIL("no sensorcl::Error thrown for " << path);
  } catch (const Error& e) {
    CHECK(e.where() == path.string());
    CHECK(std::string(e.what()).find(path.string()) != std::string::npos);
    CHECK_MESSAGE(e.reason().find(reason) != std::string::npos, e.what());
  }
}

}  // namespace

TEST_CASE("image io: EXR round-trips 1-, 3- and 4-component channels bit for bit, +inf and NaN included") {
  TempDir dir;
  for (uint32_t components : {1u, 3u, 4u}) {
    for (const auto& size : {std::pair<uint32_t, uint32_t>{1, 1}, {32, 18}, {7, 3}, {1, 50}}) {
      const uint32_t w = size.first, h = size.second;  // clang before 16 cannot CAPTURE a structured binding
      CAPTURE(components);
      CAPTURE(w);
      CAPTURE(h);
      const Channel c = test_channel("range", w, h, components);
      const fs::path file =
          dir / cat({"c", std::to_string(components), "_", std::to_string(w), "x", std::to_string(h), ".exr"});
      write_exr(file, c);
      check_same_bits(c, read_exr(file));
    }
  }
  // A typical range image: +inf where nothing was hit.
  Channel range("range", 4, 2, 1, std::vector<float>{1.5f, INFINITY, 199.99f, 0.25f, INFINITY, INFINITY, 3.0f, 42.0f});
  write_exr(dir / "range.exr", range);
  const Channel back = read_exr(dir / "range.exr");
  check_same_bits(range, back);
  CHECK(std::isinf(back.at(1, 0)));
  CHECK(back.at(1, 0) > 0);
  CHECK(back.at(3, 1) == 42.0f);
}

TEST_CASE("image io: EXR files have the documented layout: Y, RGB, RGBA or C0..Cn-1, FLOAT, ZIP") {
  TempDir dir;
  const std::vector<std::pair<uint32_t, std::vector<std::string>>> cases = {
      {1, {"Y"}},
      {2, {"C0", "C1"}},
      {3, {"B", "G", "R"}},  // the channel list is stored sorted by name
      {4, {"A", "B", "G", "R"}},
      {5, {"C0", "C1", "C2", "C3", "C4"}},
      {11, {"C0", "C1", "C10", "C2", "C3", "C4", "C5", "C6", "C7", "C8", "C9"}},
  };
  for (const auto& entry : cases) {
    const auto& [count, names] = entry;
    const uint32_t components = count;  // clang before 16 cannot CAPTURE a structured binding
    CAPTURE(components);
    const Channel c = test_channel("points", 5, 2, components);
    const fs::path file = dir / cat({"n", std::to_string(components), ".exr"});
    write_exr(file, c);
    const ExrHeader h = parse_exr_header(slurp(file));
    CHECK(names_of(h) == names);
    CHECK(h.compression == 3);
    CHECK(!h.tiled);
    CHECK(h.channel_attribute == "points");
    check_same_bits(c, read_exr(file));  // every component count reads back
  }
  // Same channel, same bytes.
  const Channel c = test_channel("range", 16, 9, 1);
  write_exr(dir / "a.exr", c);
  write_exr(dir / "b.exr", c);
  CHECK(slurp(dir / "a.exr") == slurp(dir / "b.exr"));
  // The name is metadata only: an unnamed channel reads back unnamed.
  write_exr(dir / "unnamed.exr", test_channel("", 2, 2, 1));
  CHECK(read_exr(dir / "unnamed.exr").name.empty());
}

TEST_CASE("image io: EXR errors are sensorcl::Error naming the file") {
  TempDir dir;
  check_error_names(dir / "missing.exr", [&] { read_exr(dir / "missing.exr"); });
  {
    std::ofstream(dir / "text.exr") << "not an image\n";
  }
  check_error_names(dir / "text.exr", [&] { read_exr(dir / "text.exr"); });
  {
    // A truncated file: a valid header whose pixels are cut off.
    write_exr(dir / "whole.exr", test_channel("range", 64, 64, 1));
    const std::string whole = slurp(dir / "whole.exr");
    std::ofstream(dir / "cut.exr", std::ios::binary) << whole.substr(0, whole.size() / 2);
  }
  check_error_names(dir / "cut.exr", [&] { read_exr(dir / "cut.exr"); });

  Channel bad = test_channel("range", 4, 4, 1);
  bad.width = 5;  // 16 values for 5 x 4
  check_error_names(dir / "short.exr", [&] { write_exr(dir / "short.exr", bad); });
  CHECK(!fs::exists(dir / "short.exr"));
  check_error_names(dir / "empty.exr", [&] { write_exr(dir / "empty.exr", Channel("range", ElementType::Float32, 0, 1, 1)); });
  const fs::path nowhere = dir / "no_such_dir" / "x.exr";
  check_error_names(nowhere, [&] { write_exr(nowhere, test_channel("range", 2, 2, 1)); });
}

TEST_CASE("image io: PNG round-trips gray, gray+alpha, RGB and RGBA, 8 bits, through libpng") {
  TempDir dir;
  const uint32_t formats[] = {PNG_FORMAT_GRAY, PNG_FORMAT_GA, PNG_FORMAT_RGB, PNG_FORMAT_RGBA};
  for (uint32_t channels = 1; channels <= 4; ++channels) {
    for (const auto& size : {std::pair<uint32_t, uint32_t>{1, 1}, {32, 18}, {5, 7}}) {
      const uint32_t w = size.first, h = size.second;  // clang before 16 cannot CAPTURE a structured binding
      CAPTURE(channels);
      CAPTURE(w);
      CAPTURE(h);
      std::vector<uint8_t> pixels(size_t(w) * h * channels);
      for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>((i * 37 + i / 7) & 0xff);
      pixels[0] = 0;
      if (pixels.size() > 1) pixels[1] = 255;
      const fs::path file = dir / cat({"p", std::to_string(channels), "_", std::to_string(w), ".png"});
      write_png(file, pixels, w, h, channels);
      const PngImage back = libpng_read(file);
      CHECK(back.width == w);
      CHECK(back.height == h);
      CHECK(back.format == formats[channels - 1]);  // stored as that colour type, 8 bits (no LINEAR flag)
      CHECK(back.pixels == pixels);
      // Same pixels, same bytes.
      write_png(dir / "again.png", pixels, w, h, channels);
      CHECK(slurp(dir / "again.png") == slurp(file));
    }
  }
}

TEST_CASE("image io: PNG errors are sensorcl::Error naming the file") {
  TempDir dir;
  const std::vector<uint8_t> six(6, 128);
  check_error_names(dir / "a.png", [&] { write_png(dir / "a.png", six, 2, 2, 1); });  // 4 needed
  check_error_names(dir / "b.png", [&] { write_png(dir / "b.png", six, 1, 1, 5); });
  check_error_names(dir / "c.png", [&] { write_png(dir / "c.png", six, 6, 1, 0); });
  check_error_names(dir / "d.png", [&] { write_png(dir / "d.png", {}, 0, 0, 1); });
  const fs::path nowhere = dir / "no_such_dir" / "x.png";
  check_error_names(nowhere, [&] { write_png(nowhere, six, 2, 1, 3); });
  CHECK(!fs::exists(dir / "a.png"));
}

TEST_CASE("image io: range_to_gray8 maps near bright, far dim, no return black") {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const Channel range("range", 9, 1, 1, std::vector<float>{0.0f, 100.0f, 200.0f, 300.0f, inf, nan, -1.0f, 1e-6f, 199.0f});
  const std::vector<uint8_t> gray = range_to_gray8(range, 200.0f);
  // 1 + round(254 * (1 - r / 200)) for finite r >= 0, clamped at the scale.
  const std::vector<uint8_t> expected = {255, 128, 1, 1, 0, 0, 0, 255, 2};
  CHECK(gray == expected);

  // Monotone: nearer is never darker, and every hit is brighter than black.
  Channel ramp("range", ElementType::Float32, 1000, 1, 1);
  for (int i = 0; i < 1000; ++i) ramp.floats()[size_t(i)] = 0.25f * i;
  const auto g = range_to_gray8(ramp, 200.0f);
  for (size_t i = 1; i < g.size(); ++i) CHECK(g[i] <= g[i - 1]);
  for (uint8_t v : g) CHECK(v >= 1);

  CHECK_THROWS_AS(range_to_gray8(range, 0.0f), Error);
  CHECK_THROWS_AS(range_to_gray8(range, inf), Error);
  CHECK_THROWS_AS(range_to_gray8(range, nan), Error);
  CHECK_THROWS_AS(range_to_gray8(Channel("rgb", 1, 1, 3, std::vector<float>{1, 2, 3}), 10.0f), Error);
  Channel short_range("range", 3, 1, 1, std::vector<float>{1, 2, 3});
  short_range.width = 2, short_range.height = 2;  // 3 values for 2 x 2
  CHECK_THROWS_AS(range_to_gray8(short_range, 10.0f), Error);
  CHECK_THROWS_AS(range_to_gray8(Channel("ids", 3, 1, 1, std::vector<uint32_t>{1, 2, 3}), 10.0f), Error);
}

namespace {

// The process's peak resident memory (VmHWM) in MB since reset_peak_memory().
void reset_peak_memory() { std::ofstream("/proc/self/clear_refs") << "5"; }
double peak_memory_mb() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

uint32_t crc32(const std::string& bytes) {
  uint32_t crc = 0xFFFFFFFFu;
  for (unsigned char b : bytes) {
    crc ^= b;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void put_be32(std::string& s, size_t at, uint32_t v) {
  for (int k = 0; k < 4; ++k) s[at + k] = static_cast<char>(v >> (24 - 8 * k));
}

std::string gradient_jpeg(uint32_t w, uint32_t h) {
  std::vector<uint8_t> pixels(size_t(w) * h * 3);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 7);
  return test::encode_jpeg(pixels, w, h, 3);
}

}  // namespace

TEST_CASE("image io: a truncated JPEG is an error, not an image completed in grey (fuzzer)") {
  TempDir dir;
  const std::string whole = gradient_jpeg(64, 64);
  std::ofstream(dir / "whole.jpg", std::ios::binary) << whole;
  CHECK(read_rgb8(dir / "whole.jpg").height == 64);
  std::ofstream(dir / "cut.jpg", std::ios::binary) << whole.substr(0, whole.size() / 2);
  check_error_names(dir / "cut.jpg", [&] { read_rgb8(dir / "cut.jpg"); });
}

TEST_CASE("image io: a JPEG header declaring more rows than its data holds fails without allocating them (fuzzer)") {
  TempDir dir;
  std::string bytes = gradient_jpeg(16, 16);
  const size_t sof = bytes.find("\xFF\xC0");  // baseline frame header: FF C0, length, precision, height, width
  REQUIRE(sof != std::string::npos);
  bytes[sof + 5] = static_cast<char>(60000 >> 8);
  bytes[sof + 6] = static_cast<char>(60000 & 0xFF);
  std::ofstream(dir / "tall.jpg", std::ios::binary) << bytes;
  check_error_names(dir / "tall.jpg", [&] { read_rgb8(dir / "tall.jpg"); });
}

TEST_CASE("image io: a JPEG over the reader's pixel limit is refused before decoding (fuzzer: 3.4 GB in a small file)") {
  TempDir dir;
  std::string bytes = gradient_jpeg(16, 16);
  const size_t sof = bytes.find("\xFF\xC0");
  REQUIRE(sof != std::string::npos);
  for (size_t at : {sof + 5, sof + 7}) {  // height, then width: 20000 x 20000 = 400 Mpx
    bytes[at] = static_cast<char>(20000 >> 8);
    bytes[at + 1] = static_cast<char>(20000 & 0xFF);
  }
  std::ofstream(dir / "huge.jpg", std::ios::binary) << bytes;
  check_error_names(dir / "huge.jpg", [&] { read_rgb8(dir / "huge.jpg"); }, "20000 x 20000 px is more than the reader's limit");
  // 8000 x 8000 (64 Mpx) is within the limit: it fails on its missing data, not on its size.
  for (size_t at : {sof + 5, sof + 7}) {
    bytes[at] = static_cast<char>(8000 >> 8);
    bytes[at + 1] = static_cast<char>(8000 & 0xFF);
  }
  std::ofstream(dir / "large.jpg", std::ios::binary) << bytes;
  try {
    read_rgb8(dir / "large.jpg");
    FAIL("a JPEG without its data was read");
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("limit") == std::string::npos);
  }
}

TEST_CASE("image io: a PNG header declaring more pixels than the file can hold is refused before decoding (fuzzer)") {
  TempDir dir;
  write_png(dir / "small.png", {1, 2, 3, 4}, 2, 2, 1);
  std::string bytes = slurp(dir / "small.png");
  // IHDR: length at 8, "IHDR" at 12, width at 16, height at 20, CRC of type and data at 29.
  REQUIRE(bytes.substr(12, 4) == "IHDR");
  put_be32(bytes, 16, 2000);
  put_be32(bytes, 20, 2000);
  put_be32(bytes, 29, crc32(bytes.substr(12, 17)));
  std::ofstream(dir / "huge.png", std::ios::binary) << bytes;
  check_error_names(dir / "huge.png", [&] { read_rgb8(dir / "huge.png"); },
                    "2000 x 2000 px, more than its");
}

// A small valid EXR (one 4 x 4 channel) as bytes, corrupted one attribute at
// a time by the tests below.
struct SmallExr {
  std::string bytes;
  explicit SmallExr(const TempDir& dir) {
    write_exr(dir / "small.exr", test_channel("range", 4, 4, 1));
    bytes = slurp(dir / "small.exr");
  }
  // Offset of the int32 size of attribute (name, type); its value follows.
  size_t size_at(const std::string& name, const std::string& type) const {
    const std::string key = name + '\0' + type + '\0';
    const size_t at = bytes.find(key);
    REQUIRE(at != std::string::npos);
    return at + key.size();
  }
  void set_int(size_t offset, int32_t value) { std::memcpy(&bytes[offset], &value, 4); }
  // read_exr refuses the bytes with `reason`, without allocating 100 MB.
  void check_refused(const TempDir& dir, const std::string& reason = "") const {
    const fs::path path = dir / "bad.exr";
    std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
    reset_peak_memory();
    const double before = peak_memory_mb();
    check_error_names(path, [&] { read_exr(path); }, reason);
    CHECK(peak_memory_mb() - before < 100);
  }
};

TEST_CASE("image io: an EXR header attribute declaring more bytes than the file has is refused before OpenEXR allocates them (fuzzer)") {
  TempDir dir;
  SmallExr exr(dir);
  exr.set_int(exr.size_at("sensorclChannel", "string"), 200000000);  // OpenEXR 3.1 would allocate 200 MB for it
  exr.check_refused(dir, "attribute 'sensorclChannel' declares 200000000 bytes");
}

TEST_CASE("image io: a multi-part EXR's later header declaring more bytes than the file has is refused (fuzzer)") {
  TempDir dir;
  SmallExr exr(dir);
  // End of the first header: walk its attributes up to the empty name.
  size_t pos = 8;
  while (exr.bytes[pos] != '\0') {
    pos = exr.bytes.find('\0', pos) + 1;  // name
    pos = exr.bytes.find('\0', pos) + 1;  // type
    int32_t size = 0;
    std::memcpy(&size, &exr.bytes[pos], 4);
    pos += 4 + size_t(size);
  }
  // The multi-part flag, and a second header with a 2 GB string right after the first.
  exr.bytes[5] = char(exr.bytes[5] | 0x10);
  std::string second("name\0string\0", 12);
  second += std::string(4, '\0');
  exr.bytes.insert(pos + 1, second + "abc");
  exr.set_int(pos + 1 + 12, 0x7e7e0005);  // OpenEXR 3.1 would allocate 2.1 GB for it
  exr.check_refused(dir, "attribute 'name' declares 2122186757 bytes");
}

TEST_CASE("image io: an EXR channel list that does not end at its declared size is refused (fuzzer)") {
  TempDir dir;
  SmallExr exr(dir);
  // The list is "Y\0" + 16 bytes + "\0" (19 bytes): claim 18, so OpenEXR reads its end
  // marker as the next attribute's name and goes on out of step with the header.
  exr.set_int(exr.size_at("channels", "chlist"), 18);
  exr.check_refused(dir, "channel list does not end where its attribute size says");
}

TEST_CASE("image io: an EXR channel list whose last byte is not its end marker is refused (fuzzer)") {
  TempDir dir;
  SmallExr exr(dir);
  // "Y\0" + 16 bytes + "\0": the size is right, but the end marker is
  // overwritten, so OpenEXR reads on into the next attribute as channels
  // (the fuzzer's case made it allocate 1.8 GB for a string of a 194-byte file).
  const size_t list = exr.size_at("channels", "chlist") + 4;
  REQUIRE(exr.bytes[list + 18] == '\0');
  exr.bytes[list + 18] = 'n';
  exr.check_refused(dir, "channel list does not end where its attribute size says");
}

TEST_CASE("image io: an EXR attribute whose size disagrees with its type is refused") {
  // OpenEXR reads a box2i as 16 bytes whatever its size says: 15 would put
  // the rest of the header out of step with the sizes the reader checks.
  struct Case {
    const char *name, *type;
    int32_t size;
  };
  for (const Case c : {Case{"dataWindow", "box2i", 16}, Case{"compression", "compression", 1}}) {
    CAPTURE(c.type);
    TempDir dir;
    SmallExr exr(dir);
    const size_t at = exr.size_at(c.name, c.type);
    int32_t declared = 0;
    std::memcpy(&declared, &exr.bytes[at], 4);
    CHECK(declared == c.size);
    exr.set_int(at, c.size - 1);
    exr.check_refused(dir, "its type takes");
  }
}

TEST_CASE("image io: an EXR whose rows OpenEXR would buffer in over 256 MB is refused before opening (fuzzer)") {
  TempDir dir;
  SmallExr exr(dir);
  exr.set_int(exr.size_at("dataWindow", "box2i") + 4 + 8, (1 << 20) - 1);  // 2^20 px of 1 channel: 4 MB a row
  exr.bytes[exr.size_at("compression", "compression") + 4] = 9;             // DWAB: 256 rows per chunk, 1 GB
  exr.check_refused(dir, "MB per compressed chunk");
}

TEST_CASE("image io: an EXR data window far wider than the file's data fails without allocating it (fuzzer)") {
  TempDir dir;
  SmallExr exr(dir);
  exr.set_int(exr.size_at("dataWindow", "box2i") + 4 + 8, 9999999);  // 10^7 x 4 px: 160 MB of floats
  exr.check_refused(dir);
}

// --- Typed channels: uint32 EXR, 8- and 16-bit PNG --------------------------

namespace {

// An uncompressed scan-line EXR written by hand from the OpenEXR file layout
// (magic, version 2, attributes, end byte, one offset per line, then per line
// y, byte count and each channel's samples in name order), independent of
// OpenEXR's writer. `types` maps each channel (sorted by name) to its pixel
// type (0 UINT, 1 HALF, 2 FLOAT); `line(y)` gives the samples of line y.
template <class Line>
std::string hand_exr(const std::vector<std::pair<std::string, int>>& types, int32_t width, int32_t height, Line line) {
  std::string s("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);
  const auto i32 = [&](int32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); };
  const auto attribute = [&](const std::string& name, const std::string& type, const std::string& value) {
    s.append(name).push_back('\0');
    s.append(type).push_back('\0');
    i32(int32_t(value.size()));
    s.append(value);
  };
  const auto box = [&](int32_t x1, int32_t y1) {
    std::string b(16, '\0');
    const int32_t v[4] = {0, 0, x1, y1};
    std::memcpy(b.data(), v, 16);
    return b;
  };
  std::string chlist;
  for (const auto& [name, type] : types) {
    chlist.append(name).push_back('\0');
    const int32_t fields[4] = {type, 0, 1, 1};  // type, pLinear + reserved, x and y sampling
    chlist.append(reinterpret_cast<const char*>(fields), 16);
  }
  chlist.push_back('\0');
  const float one = 1.0f, zero[2] = {0, 0};
  attribute("channels", "chlist", chlist);
  attribute("compression", "compression", std::string(1, '\0'));
  attribute("dataWindow", "box2i", box(width - 1, height - 1));
  attribute("displayWindow", "box2i", box(width - 1, height - 1));
  attribute("lineOrder", "lineOrder", std::string(1, '\0'));
  attribute("pixelAspectRatio", "float", std::string(reinterpret_cast<const char*>(&one), 4));
  attribute("screenWindowCenter", "v2f", std::string(reinterpret_cast<const char*>(zero), 8));
  attribute("screenWindowWidth", "float", std::string(reinterpret_cast<const char*>(&one), 4));
  s.push_back('\0');
  std::vector<std::string> lines;
  for (int32_t y = 0; y < height; ++y) lines.push_back(line(y));
  uint64_t offset = s.size() + 8 * size_t(height);
  for (const auto& l : lines) {
    s.append(reinterpret_cast<const char*>(&offset), 8);
    offset += 8 + l.size();
  }
  for (int32_t y = 0; y < height; ++y) {
    i32(y);
    i32(int32_t(lines[size_t(y)].size()));
    s.append(lines[size_t(y)]);
  }
  return s;
}

template <class T>
std::string raw(std::initializer_list<T> values) {
  std::string s;
  for (T v : values) s.append(reinterpret_cast<const char*>(&v), sizeof v);
  return s;
}

// A PNG decoder in Python from the PNG specification (chunks, zlib,
// filters 0-4; non-interlaced, as write_png writes): prints
// "width height bit_depth colour_type" and then every sample, one per line.
// Independent of libpng.
constexpr const char* kPngDecoder = R"(import struct, sys, zlib
data = open(sys.argv[1], 'rb').read()
assert data[:8] == b'\x89PNG\r\n\x1a\n'
pos, idat = 8, b''
while pos < len(data):
    n, kind = struct.unpack('>I4s', data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b'IHDR': w, h, depth, ctype, _, _, interlace = struct.unpack('>IIBBBBB', body)
    if kind == b'IDAT': idat += body
    pos += 12 + n
assert interlace == 0
comps = {0: 1, 4: 2, 2: 3, 6: 4}[ctype]
bpp = comps * depth // 8
stride = w * bpp
raw = zlib.decompress(idat)
rows, prev = [], bytearray(stride)
for y in range(h):
    f = raw[y * (stride + 1)]
    line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
    for i in range(stride):
        a = line[i - bpp] if i >= bpp else 0
        b = prev[i]
        c = prev[i - bpp] if i >= bpp else 0
        if f == 1: line[i] = (line[i] + a) & 255
        elif f == 2: line[i] = (line[i] + b) & 255
        elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    rows.append(line)
    prev = line
print(w, h, depth, ctype)
for line in rows:
    for i in range(0, stride, depth // 8):
        print(line[i] if depth == 8 else (line[i] << 8) | line[i + 1])
)";

// The samples of `png` as the Python decoder sees them: header line, samples.
std::pair<std::string, std::vector<uint32_t>> python_png(const TempDir& dir, const fs::path& png) {
  std::ofstream(dir / "decode_png.py") << kPngDecoder;
  const test::ProcessResult r = test::run_process(dir, "/usr/bin/python3 decode_png.py " + test::quote(png));
  REQUIRE_MESSAGE(r.code == 0, r.err);
  std::istringstream in(r.out);
  std::string header;
  std::getline(in, header);
  std::vector<uint32_t> samples;
  for (uint32_t v; in >> v;) samples.push_back(v);
  return {header, samples};
}

}  // namespace

TEST_CASE("image io: uint32 channels (ids) are EXR UINT and read back as uint32, every value of 32 bits") {
  TempDir dir;
  for (uint32_t components : {1u, 2u, 3u, 4u}) {
    CAPTURE(components);
    std::vector<uint32_t> ids(size_t(7) * 3 * components);
    for (size_t i = 0; i < ids.size(); ++i) ids[i] = uint32_t(i * 2654435761u);  // all 32 bits in play
    ids[0] = kNoId;
    const Channel c("instance", 7, 3, components, ids, "1");
    const fs::path file = dir / cat({"ids", std::to_string(components), ".exr"});
    write_exr(file, c);
    const ExrHeader h = parse_exr_header(slurp(file));
    REQUIRE(h.channels.size() == components);
    for (const auto& ch : h.channels) CHECK(ch.second == 0);  // UINT
    CHECK(h.channel_attribute == "instance");
    const Channel back = read_exr(file);
    CHECK(back.type() == ElementType::UInt32);
    CHECK(back.name == "instance");
    CHECK(back.width == 7);
    CHECK(back.height == 3);
    CHECK(back.components == components);
    CHECK(std::ranges::equal(back.values<uint32_t>(), ids));
  }
  // Types EXR cannot hold losslessly, or that belong in PNG, are refused.
  for (ElementType t : {ElementType::UInt8, ElementType::UInt16, ElementType::Float64}) {
    CAPTURE(element_type_name(t));
    check_error_names(dir / "t.exr", [&] { write_exr(dir / "t.exr", Channel("c", t, 2, 2, 1)); }, element_type_name(t));
  }
}

TEST_CASE("image io: read_exr of hand-written files: HALF gives float32, all-UINT uint32, UINT mixed with FLOAT float32") {
  TempDir dir;
  // HALF 1, 0.5, -2, 65504 (largest half), +inf, 2^-24 (smallest subnormal).
  const std::string half = hand_exr({{"Y", 1}}, 3, 2, [](int32_t y) {
    return y == 0 ? raw<uint16_t>({0x3C00, 0x3800, 0xC000}) : raw<uint16_t>({0x7BFF, 0x7C00, 0x0001});
  });
  std::ofstream(dir / "half.exr", std::ios::binary) << half;
  const Channel h = read_exr(dir / "half.exr");
  CHECK(h.type() == ElementType::Float32);
  REQUIRE(h.size() == 6);
  const std::vector<float> expected = {1.0f, 0.5f, -2.0f, 65504.0f, INFINITY, std::ldexp(1.0f, -24)};
  CHECK(std::ranges::equal(h.floats(), expected));

  const std::string uints = hand_exr({{"Y", 0}}, 2, 1, [](int32_t) { return raw<uint32_t>({7, 0xFFFFFFFFu}); });
  std::ofstream(dir / "uint.exr", std::ios::binary) << uints;
  const Channel u = read_exr(dir / "uint.exr");
  CHECK(u.type() == ElementType::UInt32);
  CHECK(std::ranges::equal(u.values<uint32_t>(), std::vector<uint32_t>{7, 0xFFFFFFFFu}));

  // Channels sorted by name: B (FLOAT), G (UINT), R (HALF); components R, G, B.
  const std::string mixed = hand_exr({{"B", 2}, {"G", 0}, {"R", 1}}, 1, 1, [](int32_t) {
    return raw<float>({0.25f}) + raw<uint32_t>({9}) + raw<uint16_t>({0x3C00});
  });
  std::ofstream(dir / "mixed.exr", std::ios::binary) << mixed;
  const Channel m = read_exr(dir / "mixed.exr");
  CHECK(m.type() == ElementType::Float32);
  CHECK(std::ranges::equal(m.floats(), std::vector<float>{1.0f, 9.0f, 0.25f}));
}

TEST_CASE("image io: typed PNG - uint8 and uint16 channels of 1 to 4 components round-trip, and an independent decoder agrees") {
  TempDir dir;
  for (uint32_t comps = 1; comps <= 4; ++comps) {
    CAPTURE(comps);
    const uint32_t w = 5, h = 3;
    std::vector<uint8_t> bytes(size_t(w) * h * comps);
    std::vector<uint16_t> words(bytes.size());
    for (size_t i = 0; i < bytes.size(); ++i) {
      bytes[i] = uint8_t(i * 53 + 7);
      words[i] = uint16_t(i * 40503u + 11);  // high and low bytes both vary
    }
    words[0] = 0, words[1] = 65535;
    const Channel c8("rgba8", w, h, comps, bytes, "1"), c16("depth16", w, h, comps, words, "1");
    const fs::path p8 = dir / cat({"c8_", std::to_string(comps), ".png"});
    const fs::path p16 = dir / cat({"c16_", std::to_string(comps), ".png"});
    write_png(p8, c8);
    write_png(p16, c16);
    // The typed writer gives the bytes of the byte-vector writer.
    write_png(dir / "bytes.png", bytes, w, h, comps);
    CHECK(slurp(dir / "bytes.png") == slurp(p8));

    const Channel b8 = read_png(p8), b16 = read_png(p16);
    CHECK(b8.type() == ElementType::UInt8);
    CHECK(b16.type() == ElementType::UInt16);
    for (const Channel* b : {&b8, &b16}) {
      CHECK(b->width == w);
      CHECK(b->height == h);
      CHECK(b->components == comps);
    }
    CHECK(std::ranges::equal(b8.values<uint8_t>(), bytes));
    CHECK(std::ranges::equal(b16.values<uint16_t>(), words));

    const int colour_type[] = {0, 4, 2, 6};
    const auto py8 = python_png(dir, p8), py16 = python_png(dir, p16);
    CHECK(py8.first == cat({"5 3 8 ", std::to_string(colour_type[comps - 1])}));
    CHECK(std::ranges::equal(py8.second, bytes));
    CHECK(py16.first == cat({"5 3 16 ", std::to_string(colour_type[comps - 1])}));
    CHECK(std::ranges::equal(py16.second, words));
  }
}

TEST_CASE("image io: typed PNG errors - other element types, other files, corrupt data - name the file") {
  TempDir dir;
  check_error_names(dir / "f.png", [&] { write_png(dir / "f.png", Channel("c", ElementType::Float32, 2, 2, 1)); },
                    "float32");
  check_error_names(dir / "u.png", [&] { write_png(dir / "u.png", Channel("c", ElementType::UInt16, 2, 2, 5)); });
  check_error_names(dir / "missing.png", [&] { read_png(dir / "missing.png"); });
  std::ofstream(dir / "photo.jpg", std::ios::binary) << gradient_jpeg(8, 8);
  check_error_names(dir / "photo.jpg", [&] { read_png(dir / "photo.jpg"); }, "not a PNG");
  write_png(dir / "whole.png", Channel("c", ElementType::UInt16, 64, 64, 3));
  const std::string whole = slurp(dir / "whole.png");
  std::ofstream(dir / "cut.png", std::ios::binary) << whole.substr(0, whole.size() / 2);
  check_error_names(dir / "cut.png", [&] { read_png(dir / "cut.png"); });
}

TEST_CASE("image io: read_png expands what other writers store: 2-bit gray to 0..255, a palette with tRNS to RGBA") {
  TempDir dir;
  // Written by Python from the PNG specification (chunks, CRC, zlib), not by libpng.
  std::ofstream(dir / "write_png.py") << R"(import struct, zlib
def chunk(kind, data):
    return struct.pack('>I', len(data)) + kind + data + struct.pack('>I', zlib.crc32(kind + data) & 0xffffffff)
def png(path, w, h, depth, ctype, rows, extra=b''):
    ihdr = chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, depth, ctype, 0, 0, 0))
    idat = chunk(b'IDAT', zlib.compress(b''.join(b'\x00' + r for r in rows)))
    open(path, 'wb').write(b'\x89PNG\r\n\x1a\n' + ihdr + extra + idat + chunk(b'IEND', b''))
png('gray2.png', 4, 1, 2, 0, [bytes([0b00011011])])
png('palette.png', 3, 1, 8, 3, [bytes([0, 1, 2])],
    chunk(b'PLTE', bytes([10, 20, 30, 40, 50, 60, 70, 80, 90])) + chunk(b'tRNS', bytes([255, 128])))
)";
  const test::ProcessResult r = test::run_process(dir, "/usr/bin/python3 write_png.py");
  REQUIRE_MESSAGE(r.code == 0, r.err);
  const Channel gray = read_png(dir / "gray2.png");
  CHECK(gray.type() == ElementType::UInt8);
  CHECK(gray.components == 1);
  CHECK(std::ranges::equal(gray.values<uint8_t>(), std::vector<uint8_t>{0, 85, 170, 255}));
  const Channel palette = read_png(dir / "palette.png");
  CHECK(palette.type() == ElementType::UInt8);
  CHECK(palette.components == 4);
  CHECK(std::ranges::equal(palette.values<uint8_t>(),
                           std::vector<uint8_t>{10, 20, 30, 255, 40, 50, 60, 128, 70, 80, 90, 255}));
}
