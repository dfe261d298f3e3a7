#include "sensorcl/sensors/pointcloud_io.hpp"

#include <bit>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/text_encoding.hpp"

namespace sensorcl {
namespace {

const char* const kFields = "x y z intensity ring time return";
const char* const kSizes = "4 4 4 4 2 4 1";
const char* const kTypes = "F F F F U F U";
const char* const kCounts = "1 1 1 1 1 1 1";

void check_point(const LidarPoint& p, size_t i, const std::string& where) {
  if (p.ring > 0xFFFFu)
    throw Error("point " + std::to_string(i) + " has ring " + std::to_string(p.ring) + ", above 65535 (uint16)", where);
  if (p.return_index > 0xFFu)
    throw Error("point " + std::to_string(i) + " has return index " + std::to_string(p.return_index) +
                    ", above 255 (uint8)",
                where);
}

template <class T>
void put_le(std::string& out, T value) {
  static_assert(std::is_trivially_copyable_v<T>);
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  out.append(reinterpret_cast<const char*>(bytes), sizeof(T));
}

template <class T>
T get_le(const char* p) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

// The packed records of `points`, field order x y z intensity ring time return.
std::string pack(const std::vector<LidarPoint>& points, const std::string& where) {
  std::string out;
  out.reserve(points.size() * kPointRecordBytes);
  for (size_t i = 0; i < points.size(); ++i) {
    const LidarPoint& p = points[i];
    check_point(p, i, where);
    put_le(out, p.x);
    put_le(out, p.y);
    put_le(out, p.z);
    put_le(out, p.intensity);
    put_le(out, static_cast<uint16_t>(p.ring));
    put_le(out, p.time);
    put_le(out, static_cast<uint8_t>(p.return_index));
  }
  return out;
}

void write_all(const std::filesystem::path& path, const std::string& header, const std::string& data) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error("cannot open for writing", path.string());
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  out.close();
  if (!out) throw Error("cannot write", path.string());
}

void append_float(std::string& out, float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  out += buf;
}

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}

// "a  b\tc" -> "a b c", for comparing header values.
std::string normalize(const std::string& s) {
  std::istringstream in(s);
  std::string word, out;
  while (in >> word) out += (out.empty() ? "" : " ") + word;
  return out;
}

bool parse_unsigned(const std::string& s, unsigned long long& value) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && p == end && !s.empty();
}

bool parse_float(std::string_view s, float& value) {
  // from_chars accepts "nan", "inf" and "-inf" (what PCL writes for invalid
  // points) but not a leading '+'.
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && p == end && !s.empty();
}

}  // namespace

void write_pcd(const std::filesystem::path& path, const std::vector<LidarPoint>& points, bool binary) {
  const std::string where = path.string();
  const std::string n = std::to_string(points.size());
  std::string header = "# .PCD v0.7 - Point Cloud Data file format\n"
                       "VERSION 0.7\n";
  header += std::string("FIELDS ") + kFields + "\n";
  header += std::string("SIZE ") + kSizes + "\n";
  header += std::string("TYPE ") + kTypes + "\n";
  header += std::string("COUNT ") + kCounts + "\n";
  header += "WIDTH " + n + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + n + "\n";
  header += binary ? "DATA binary\n" : "DATA ascii\n";
  std::string data;
  if (binary) {
    data = pack(points, where);
  } else {
    data.reserve(points.size() * 64);
    for (size_t i = 0; i < points.size(); ++i) {
      const LidarPoint& p = points[i];
      check_point(p, i, where);
      append_float(data, p.x);
      data += ' ';
      append_float(data, p.y);
      data += ' ';
      append_float(data, p.z);
      data += ' ';
      append_float(data, p.intensity);
      data += ' ';
      data += std::to_string(p.ring);
      data += ' ';
      append_float(data, p.time);
      data += ' ';
      data += std::to_string(p.return_index);
      data += '\n';
    }
  }
  write_all(path, header, data);
}

void write_ply_points(const std::filesystem::path& path, const std::vector<LidarPoint>& points) {
  const std::string where = path.string();
  std::string header = "ply\n"
                       "format binary_little_endian 1.0\n"
                       "comment SensorCL lidar point cloud (sensor frame, metres; time in s after frame start)\n";
  header += "element vertex " + std::to_string(points.size()) + "\n";
  header += "property float x\n"
            "property float y\n"
            "property float z\n"
            "property float intensity\n"
            "property ushort ring\n"
            "property float time\n"
            "property uchar return\n"
            "end_header\n";
  write_all(path, header, pack(points, where));
}

std::vector<LidarPoint> read_pcd(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open for reading", where);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error("cannot read", where);
  check_text_encoding(std::string_view(text).substr(0, text.find('\n')), where);  // the body may be binary

  // Header: "KEY values" lines up to and including DATA; '#' lines are comments.
  size_t pos = 0, line_no = 0;
  std::string fields, sizes, types, counts, data_kind;
  unsigned long long width = 0, height = 0, points = 0;
  bool have_version = false, have_width = false, have_height = false, have_points = false, have_data = false;
  while (!have_data) {
    if (pos >= text.size()) throw Error("PCD header ends before its DATA line", where);
    const size_t eol = text.find('\n', pos);
    const size_t end = eol == std::string::npos ? text.size() : eol;
    const std::string line = trim(std::string_view(text).substr(pos, end - pos));
    pos = eol == std::string::npos ? text.size() : eol + 1;
    ++line_no;
    const std::string at = where + ":" + std::to_string(line_no);
    if (line.empty() || line[0] == '#') continue;
    const auto space = line.find_first_of(" \t");
    const std::string key = line.substr(0, space);
    const std::string value = space == std::string::npos ? "" : normalize(line.substr(space + 1));
    auto number = [&](unsigned long long& out) {
      if (!parse_unsigned(value, out)) throw Error(key + " expects a non-negative integer, got '" + value + "'", at);
    };
    if (key == "VERSION") {
      if (value != "0.7" && value != ".7") throw Error("unsupported PCD VERSION '" + value + "' (0.7 expected)", at);
      have_version = true;
    } else if (key == "FIELDS") {
      fields = value;
    } else if (key == "SIZE") {
      sizes = value;
    } else if (key == "TYPE") {
      types = value;
    } else if (key == "COUNT") {
      counts = value;
    } else if (key == "WIDTH") {
      number(width);
      have_width = true;
    } else if (key == "HEIGHT") {
      number(height);
      have_height = true;
    } else if (key == "VIEWPOINT") {
      // Ignored: SensorCL clouds are in the sensor frame.
    } else if (key == "POINTS") {
      number(points);
      have_points = true;
    } else if (key == "DATA") {
      data_kind = value;
      have_data = true;
    } else {
      throw Error("unknown PCD header line '" + key + "'", at);
    }
  }
  if (!have_version) throw Error("PCD header has no VERSION line", where);
  if (fields != kFields)
    throw Error("PCD FIELDS '" + fields + "' are not the SensorCL lidar layout '" + kFields + "'", where);
  if (sizes != kSizes) throw Error("PCD SIZE '" + sizes + "' is not '" + kSizes + "'", where);
  if (types != kTypes) throw Error("PCD TYPE '" + types + "' is not '" + kTypes + "'", where);
  if (!counts.empty() && counts != kCounts) throw Error("PCD COUNT '" + counts + "' is not '" + kCounts + "'", where);
  if (!have_width || !have_height) throw Error("PCD header lacks WIDTH or HEIGHT", where);
  if (!have_points) points = width * height;
  if (width != 0 && height > std::numeric_limits<unsigned long long>::max() / width)
    throw Error("PCD WIDTH x HEIGHT is too large", where);
  if (width * height != points)
    throw Error("PCD WIDTH x HEIGHT (" + std::to_string(width) + " x " + std::to_string(height) +
                    ") differs from POINTS " + std::to_string(points),
                where);

  std::vector<LidarPoint> out;
  if (data_kind == "binary") {
    const size_t available = text.size() - pos;
    if (points > available / kPointRecordBytes || points * kPointRecordBytes != available)
      throw Error("binary PCD data has " + std::to_string(available) + " bytes, " + std::to_string(points) +
                      " points of " + std::to_string(kPointRecordBytes) + " bytes expected",
                  where);
    out.reserve(points);
    for (const char* p = text.data() + pos; out.size() < points; p += kPointRecordBytes) {
      LidarPoint q;
      q.x = get_le<float>(p);
      q.y = get_le<float>(p + 4);
      q.z = get_le<float>(p + 8);
      q.intensity = get_le<float>(p + 12);
      q.ring = get_le<uint16_t>(p + 16);
      q.time = get_le<float>(p + 18);
      q.return_index = get_le<uint8_t>(p + 22);
      out.push_back(q);
    }
  } else if (data_kind == "ascii") {
    std::string_view rest = std::string_view(text).substr(pos);
    while (!rest.empty()) {
      const size_t eol = rest.find('\n');
      const std::string_view raw = rest.substr(0, eol);
      rest = eol == std::string_view::npos ? std::string_view{} : rest.substr(eol + 1);
      ++line_no;
      const std::string line = trim(raw);
      if (line.empty()) continue;
      const std::string at = where + ":" + std::to_string(line_no);
      if (out.size() == points) throw Error("more data lines than POINTS " + std::to_string(points), at);
      std::istringstream s(line);
      std::string tok[8];
      int n = 0;
      while (n < 8 && s >> tok[n]) ++n;
      if (n != 7) throw Error("a PCD point line needs 7 values (" + std::string(kFields) + ")", at);
      LidarPoint q;
      float* floats[] = {&q.x, &q.y, &q.z, &q.intensity};
      for (int i = 0; i < 4; ++i)
        if (!parse_float(tok[i], *floats[i])) throw Error("'" + tok[i] + "' is not a float", at);
      if (!parse_float(tok[5], q.time)) throw Error("'" + tok[5] + "' is not a float", at);
      unsigned long long ring = 0, ret = 0;
      if (!parse_unsigned(tok[4], ring) || ring > 0xFFFFu) throw Error("ring '" + tok[4] + "' is not a uint16", at);
      if (!parse_unsigned(tok[6], ret) || ret > 0xFFu) throw Error("return '" + tok[6] + "' is not a uint8", at);
      q.ring = static_cast<uint32_t>(ring);
      q.return_index = static_cast<uint32_t>(ret);
      out.push_back(q);
    }
    if (out.size() != points)
      throw Error("PCD has " + std::to_string(out.size()) + " data lines, POINTS says " + std::to_string(points), where);
  } else {
    throw Error("unsupported PCD DATA '" + data_kind + "' (ascii or binary)", where);
  }
  return out;
}

}  // namespace sensorcl
