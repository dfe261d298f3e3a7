// PCD and PLY point clouds (sensors/pointcloud_io.hpp): the writers of
// SensorCL's record layout, and readers that map any field layout onto
// LidarPoint by field name. Both readers describe the file's record as a
// Layout (fields with type, size, count and offset) and share its decoding.
#include "sensorcl/sensors/pointcloud_io.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/text_encoding.hpp"

namespace sensorcl {
namespace {

// ---------------------------------------------------------------- writing

// The record written, field by field (one definition for PCD and PLY).
struct WrittenField {
  const char* name;
  const char* pcd_size;
  const char* pcd_type;
  const char* ply_type;
};
constexpr WrittenField kWritten[] = {
    {"x", "4", "F", "float"},       {"y", "4", "F", "float"},     {"z", "4", "F", "float"},
    {"intensity", "4", "F", "float"}, {"ring", "2", "U", "ushort"}, {"time", "4", "F", "float"},
    {"return", "1", "U", "uchar"},  {"instance", "4", "U", "uint"}, {"class", "4", "U", "uint"},
};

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

// The packed records of `points`, in kWritten's order.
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
    put_le(out, p.instance);
    put_le(out, p.class_id);
  }
  return out;
}

void append_float(std::string& out, float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  out += buf;
}

// One ASCII line per point, in kWritten's order.
std::string ascii_records(const std::vector<LidarPoint>& points, const std::string& where) {
  std::string data;
  data.reserve(points.size() * 80);
  for (size_t i = 0; i < points.size(); ++i) {
    const LidarPoint& p = points[i];
    check_point(p, i, where);
    for (float v : {p.x, p.y, p.z, p.intensity}) append_float(data, v), data += ' ';
    data += std::to_string(p.ring) + ' ';
    append_float(data, p.time);
    data += ' ' + std::to_string(p.return_index) + ' ' + std::to_string(p.instance) + ' ' +
            std::to_string(p.class_id) + '\n';
  }
  return data;
}

// "KEY v1 v2 ..." with one value per written field.
std::string written_line(const char* key, const char* WrittenField::*value) {
  std::string line = key;
  for (const WrittenField& f : kWritten) line += std::string(" ") + f.*value;
  return line + "\n";
}

void write_all(const std::filesystem::path& path, const std::string& header, const std::string& data) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw Error("cannot open for writing", path.string());
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  out.close();
  if (!out) throw Error("cannot write", path.string());
}

// ---------------------------------------------------------------- reading

// The LidarPoint member a file's field feeds.
enum class Target { None, X, Y, Z, Intensity, Ring, Time, Return, Instance, Class };
enum class Kind { Float, Unsigned, Signed };

Target target_of(std::string_view name) {
  static const std::pair<std::string_view, Target> known[] = {
      {"x", Target::X},       {"y", Target::Y},       {"z", Target::Z},           {"intensity", Target::Intensity},
      {"ring", Target::Ring}, {"time", Target::Time}, {"return", Target::Return}, {"instance", Target::Instance},
      {"class", Target::Class}};
  for (const auto& [n, t] : known)
    if (n == name) return t;
  return Target::None;
}

bool is_integer_target(Target t) {
  return t == Target::Ring || t == Target::Return || t == Target::Instance || t == Target::Class;
}

struct Field {
  std::string name;
  Kind kind = Kind::Float;
  size_t size = 4;   // bytes per value
  size_t count = 1;  // values
  Target target = Target::None;
};

// A file's point record: its fields in file order.
struct Layout {
  std::vector<Field> fields;
  size_t record_bytes = 0;  // binary
  size_t values = 0;        // ASCII values per point
  bool little_endian = true;
};

// Checks types, sizes and counts, that known fields appear once with one
// value and that x, y, z are there; sums the record's size.
void finish_layout(Layout& layout, const std::string& where) {
  constexpr size_t kMaxValues = 1 << 20;  // per point: bounds the record size
  bool seen[10] = {};
  for (const Field& f : layout.fields) {
    const bool float_size = f.size == 4 || f.size == 8;
    const bool int_size = f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8;
    if (f.kind == Kind::Float ? !float_size : !int_size)
      throw Error("field '" + f.name + "' has an unsupported size " + std::to_string(f.size) +
                      (f.kind == Kind::Float ? " for a float (4 or 8)" : " for an integer (1, 2, 4 or 8)"),
                  where);
    if (f.count == 0 || f.count > kMaxValues - layout.values)
      throw Error("field '" + f.name + "' has a count of " + std::to_string(f.count) + " values", where);
    if (f.target != Target::None) {
      if (f.count != 1) throw Error("field '" + f.name + "' must have one value per point (COUNT 1)", where);
      if (seen[int(f.target)]) throw Error("field '" + f.name + "' appears twice", where);
      seen[int(f.target)] = true;
    }
    layout.values += f.count;
    layout.record_bytes += f.size * f.count;
  }
  if (!seen[int(Target::X)] || !seen[int(Target::Y)] || !seen[int(Target::Z)])
    throw Error("the points have no x, y and z fields", where);
}

LidarPoint default_point() {
  LidarPoint q{};
  q.instance = q.class_id = kNoLidarId;
  return q;
}

// Stores `v`, read from field `f`, in its member of `q`.
void assign(LidarPoint& q, const Field& f, double v, const std::string& at) {
  if (is_integer_target(f.target)) {
    const bool id = f.target == Target::Instance || f.target == Target::Class;
    uint32_t n = kNoLidarId;
    if (!(id && v == -1.0)) {
      if (!(v >= 0 && v <= 4294967295.0 && v == std::floor(v)))
        throw Error("field '" + f.name + "' holds " + std::to_string(v) + ", not an integer in 0 .. 2^32 - 1", at);
      n = static_cast<uint32_t>(v);
    }
    if (f.target == Target::Ring) q.ring = n;
    else if (f.target == Target::Return) q.return_index = n;
    else if (f.target == Target::Instance) q.instance = n;
    else q.class_id = n;
    return;
  }
  if (std::isfinite(v) && std::abs(v) > std::numeric_limits<float>::max())
    throw Error("field '" + f.name + "' holds " + std::to_string(v) + ", beyond the range of a float", at);
  const float x = static_cast<float>(v);
  switch (f.target) {
    case Target::X: q.x = x; break;
    case Target::Y: q.y = x; break;
    case Target::Z: q.z = x; break;
    case Target::Intensity: q.intensity = x; break;
    case Target::Time: q.time = x; break;
    default: break;
  }
}

template <class T>
T get(const char* p, bool little_endian) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (little_endian != (std::endian::native == std::endian::little))
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

double binary_value(const char* p, const Field& f, bool le) {
  if (f.kind == Kind::Float) return f.size == 4 ? double(get<float>(p, le)) : get<double>(p, le);
  if (f.kind == Kind::Unsigned) {
    switch (f.size) {
      case 1: return double(get<uint8_t>(p, le));
      case 2: return double(get<uint16_t>(p, le));
      case 4: return double(get<uint32_t>(p, le));
      default: return double(get<uint64_t>(p, le));
    }
  }
  switch (f.size) {
    case 1: return double(get<int8_t>(p, le));
    case 2: return double(get<int16_t>(p, le));
    case 4: return double(get<int32_t>(p, le));
    default: return double(get<int64_t>(p, le));
  }
}

// `count` packed records from `data`.
std::vector<LidarPoint> read_binary(const Layout& layout, std::string_view data, uint64_t count, bool exact,
                                    const std::string& where) {
  const size_t record = layout.record_bytes;
  if (count > data.size() / record || (exact && count * record != data.size()))
    throw Error("binary data has " + std::to_string(data.size()) + " bytes, " + std::to_string(count) +
                    " points of " + std::to_string(record) + " bytes expected",
                where);
  std::vector<LidarPoint> out;
  out.reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    const char* p = data.data() + i * record;
    LidarPoint q = default_point();
    for (const Field& f : layout.fields) {
      if (f.target != Target::None) assign(q, f, binary_value(p, f, layout.little_endian), where);
      p += f.size * f.count;
    }
    out.push_back(q);
  }
  return out;
}

bool parse_float(std::string_view s, double& value, bool single) {
  // from_chars accepts "nan", "inf" and "-inf" (what PCL writes for invalid
  // points) but not a leading '+'.
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  if (single) {
    float f = 0;
    auto [p, ec] = std::from_chars(s.data(), end, f);
    value = f;
    return ec == std::errc() && p == end && !s.empty();
  }
  auto [p, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && p == end && !s.empty();
}

// An integer of the field's type (`size` bytes, signed or not).
bool parse_integer(std::string_view s, double& value, bool is_signed, size_t size) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const char* end = s.data() + s.size();
  const int bits = int(size) * 8;
  if (is_signed) {
    int64_t v = 0;
    auto [p, ec] = std::from_chars(s.data(), end, v);
    value = double(v);
    const int64_t limit = bits == 64 ? std::numeric_limits<int64_t>::max() : (int64_t(1) << (bits - 1)) - 1;
    return ec == std::errc() && p == end && !s.empty() && v <= limit && v >= -limit - 1;
  }
  uint64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), end, v);
  value = double(v);
  const uint64_t limit = bits == 64 ? std::numeric_limits<uint64_t>::max() : (uint64_t(1) << bits) - 1;
  return ec == std::errc() && p == end && !s.empty() && v <= limit;
}

// The next blank-separated word of `line`, or empty at its end.
std::string_view next_word(std::string_view& line) {
  const size_t b = line.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return line = {}, std::string_view{};
  line.remove_prefix(b);
  const size_t e = std::min(line.find_first_of(" \t\r"), line.size());
  const std::string_view word = line.substr(0, e);
  line.remove_prefix(e);
  return word;
}

// One point from an ASCII line of exactly layout.values values.
LidarPoint ascii_point(const Layout& layout, std::string_view line, const std::string& at) {
  LidarPoint q = default_point();
  size_t n = 0;
  for (const Field& f : layout.fields)
    for (size_t c = 0; c < f.count; ++c, ++n) {
      const std::string_view word = next_word(line);
      if (word.empty())
        throw Error("a point line needs " + std::to_string(layout.values) + " values, this has " + std::to_string(n),
                    at);
      if (f.target == Target::None) continue;
      double v = 0;
      const bool ok = f.kind == Kind::Float ? parse_float(word, v, f.size == 4)
                                            : parse_integer(word, v, f.kind == Kind::Signed, f.size);
      if (!ok)
        throw Error("'" + std::string(word) + "' is not a" +
                        (f.kind == Kind::Float ? std::string(" float") :
                         std::string(f.kind == Kind::Signed ? " signed" : "n unsigned") + " integer of " +
                             std::to_string(f.size) + " bytes") +
                        " (field '" + f.name + "')",
                    at);
      assign(q, f, v, at);
    }
  if (!next_word(line).empty())
    throw Error("a point line needs " + std::to_string(layout.values) + " values, this has more", at);
  return q;
}

// `count` points from the non-empty lines of `text`, numbered from first_line.
std::vector<LidarPoint> read_ascii(const Layout& layout, std::string_view text, uint64_t count, bool exact,
                                   size_t first_line, const std::string& where) {
  std::vector<LidarPoint> out;
  size_t line_no = first_line;
  while (!text.empty() && (exact || out.size() < count)) {
    const size_t eol = text.find('\n');
    std::string_view line = text.substr(0, eol);
    text = eol == std::string_view::npos ? std::string_view{} : text.substr(eol + 1);
    const std::string at = where + ":" + std::to_string(line_no++);
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    if (out.size() == count) throw Error("more data lines than the " + std::to_string(count) + " points declared", at);
    out.push_back(ascii_point(layout, line, at));
  }
  if (out.size() != count)
    throw Error("the file has " + std::to_string(out.size()) + " data lines, " + std::to_string(count) +
                    " points declared",
                where);
  return out;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open for reading", path.string());
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error("cannot read", path.string());
  check_text_encoding(std::string_view(text).substr(0, text.find('\n')), path.string());  // the body may be binary
  return text;
}

// Header lines: each call gives the next line (trimmed) and its number.
struct HeaderLines {
  std::string_view text;
  size_t pos = 0, line_no = 0;
  bool next(std::string& line) {
    if (pos >= text.size()) return false;
    const size_t eol = text.find('\n', pos);
    const size_t end = eol == std::string::npos ? text.size() : eol;
    std::string_view raw = text.substr(pos, end - pos);
    pos = eol == std::string::npos ? text.size() : eol + 1;
    ++line_no;
    const size_t b = raw.find_first_not_of(" \t\r"), e = raw.find_last_not_of(" \t\r");
    line = b == std::string_view::npos ? std::string() : std::string(raw.substr(b, e - b + 1));
    return true;
  }
};

std::vector<std::string> words_of(std::string_view s) {
  std::vector<std::string> out;
  for (std::string_view w = next_word(s); !w.empty(); w = next_word(s)) out.emplace_back(w);
  return out;
}

bool parse_unsigned(std::string_view s, uint64_t& value) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, value);
  return ec == std::errc() && p == end && !s.empty();
}

// The PCD header's FIELDS / SIZE / TYPE / COUNT as a Layout.
Layout pcd_layout(const std::vector<std::string>& names, const std::vector<std::string>& sizes,
                  const std::vector<std::string>& types, std::vector<std::string> counts, const std::string& where) {
  if (names.empty()) throw Error("PCD header has no FIELDS", where);
  if (counts.empty()) counts.assign(names.size(), "1");
  if (sizes.size() != names.size() || types.size() != names.size() || counts.size() != names.size())
    throw Error("PCD FIELDS, SIZE, TYPE and COUNT have " + std::to_string(names.size()) + ", " +
                    std::to_string(sizes.size()) + ", " + std::to_string(types.size()) + " and " +
                    std::to_string(counts.size()) + " entries",
                where);
  Layout layout;
  for (size_t i = 0; i < names.size(); ++i) {
    Field f;
    f.name = names[i];
    f.target = target_of(f.name);
    uint64_t size = 0, count = 0;
    if (!parse_unsigned(sizes[i], size) || size > 8) throw Error("PCD SIZE '" + sizes[i] + "' of field '" + f.name + "' is not 1, 2, 4 or 8", where);
    if (!parse_unsigned(counts[i], count)) throw Error("PCD COUNT '" + counts[i] + "' is not a count", where);
    if (types[i] == "F") f.kind = Kind::Float;
    else if (types[i] == "U") f.kind = Kind::Unsigned;
    else if (types[i] == "I") f.kind = Kind::Signed;
    else throw Error("PCD TYPE '" + types[i] + "' of field '" + f.name + "' is not F, U or I", where);
    f.size = size;
    f.count = count;
    layout.fields.push_back(f);
  }
  finish_layout(layout, where);
  return layout;
}

// PLY property type names (both spellings) to kind and size.
bool ply_type(std::string_view name, Kind& kind, size_t& size) {
  static const struct {
    std::string_view a, b;
    Kind kind;
    size_t size;
  } types[] = {{"char", "int8", Kind::Signed, 1},     {"uchar", "uint8", Kind::Unsigned, 1},
               {"short", "int16", Kind::Signed, 2},   {"ushort", "uint16", Kind::Unsigned, 2},
               {"int", "int32", Kind::Signed, 4},     {"uint", "uint32", Kind::Unsigned, 4},
               {"float", "float32", Kind::Float, 4},  {"double", "float64", Kind::Float, 8}};
  for (const auto& t : types)
    if (name == t.a || name == t.b) return kind = t.kind, size = t.size, true;
  return false;
}

}  // namespace

void write_pcd(const std::filesystem::path& path, const std::vector<LidarPoint>& points, bool binary) {
  const std::string where = path.string();
  const std::string n = std::to_string(points.size());
  std::string header = "# .PCD v0.7 - Point Cloud Data file format\n"
                       "VERSION 0.7\n";
  header += written_line("FIELDS", &WrittenField::name);
  header += written_line("SIZE", &WrittenField::pcd_size);
  header += written_line("TYPE", &WrittenField::pcd_type);
  header += "COUNT";
  for (size_t i = 0; i < std::size(kWritten); ++i) header += " 1";
  header += "\nWIDTH " + n + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + n + "\n";
  header += binary ? "DATA binary\n" : "DATA ascii\n";
  write_all(path, header, binary ? pack(points, where) : ascii_records(points, where));
}

void write_ply_points(const std::filesystem::path& path, const std::vector<LidarPoint>& points) {
  const std::string where = path.string();
  std::string header = "ply\n"
                       "format binary_little_endian 1.0\n"
                       "comment SensorCL lidar point cloud (sensor frame, metres; time in s after frame start)\n";
  header += "element vertex " + std::to_string(points.size()) + "\n";
  for (const WrittenField& f : kWritten) header += std::string("property ") + f.ply_type + " " + f.name + "\n";
  header += "end_header\n";
  write_all(path, header, pack(points, where));
}

std::vector<LidarPoint> read_pcd(const std::filesystem::path& path) {
  const std::string where = path.string();
  const std::string text = read_file(path);

  // Header: "KEY values" lines up to and including DATA; '#' lines are comments.
  HeaderLines lines{text};
  std::vector<std::string> fields, sizes, types, counts;
  std::string data_kind, line;
  uint64_t width = 0, height = 0, points = 0;
  bool have_version = false, have_width = false, have_height = false, have_points = false, have_data = false;
  while (!have_data) {
    if (!lines.next(line)) throw Error("PCD header ends before its DATA line", where);
    const std::string at = where + ":" + std::to_string(lines.line_no);
    if (line.empty() || line[0] == '#') continue;
    std::string_view rest = line;
    const std::string key(next_word(rest));
    const std::vector<std::string> values = words_of(rest);
    auto number = [&](uint64_t& out) {
      if (values.size() != 1 || !parse_unsigned(values[0], out))
        throw Error(key + " expects a non-negative integer, got '" + std::string(rest) + "'", at);
    };
    if (key == "VERSION") {
      if (values.size() != 1 || (values[0] != "0.7" && values[0] != ".7"))
        throw Error("unsupported PCD VERSION '" + std::string(rest) + "' (0.7 expected)", at);
      have_version = true;
    } else if (key == "FIELDS") fields = values;
    else if (key == "SIZE") sizes = values;
    else if (key == "TYPE") types = values;
    else if (key == "COUNT") counts = values;
    else if (key == "WIDTH") number(width), have_width = true;
    else if (key == "HEIGHT") number(height), have_height = true;
    else if (key == "VIEWPOINT") {
      // Ignored: SensorCL clouds are in the sensor frame.
    } else if (key == "POINTS") number(points), have_points = true;
    else if (key == "DATA") data_kind = values.size() == 1 ? values[0] : std::string(rest), have_data = true;
    else throw Error("unknown PCD header line '" + key + "'", at);
  }
  if (!have_version) throw Error("PCD header has no VERSION line", where);
  const Layout layout = pcd_layout(fields, sizes, types, counts, where);
  if (!have_width || !have_height) throw Error("PCD header lacks WIDTH or HEIGHT", where);
  if (width != 0 && height > std::numeric_limits<uint64_t>::max() / width)
    throw Error("PCD WIDTH x HEIGHT is too large", where);
  if (!have_points) points = width * height;
  if (width * height != points)
    throw Error("PCD WIDTH x HEIGHT (" + std::to_string(width) + " x " + std::to_string(height) +
                    ") differs from POINTS " + std::to_string(points),
                where);
  const std::string_view body = std::string_view(text).substr(lines.pos);
  if (data_kind == "binary") return read_binary(layout, body, points, true, where);
  if (data_kind == "ascii") return read_ascii(layout, body, points, true, lines.line_no + 1, where);
  throw Error("unsupported PCD DATA '" + data_kind + "' (ascii or binary)", where);
}

std::vector<LidarPoint> read_ply_points(const std::filesystem::path& path) {
  const std::string where = path.string();
  const std::string text = read_file(path);
  HeaderLines lines{text};
  std::string line;
  if (!lines.next(line) || line != "ply") throw Error("not a PLY file (no 'ply' first line)", where);
  Layout layout;
  std::string format;
  uint64_t vertices = 0;
  enum { Before, InVertex, After } state = Before;  // where the vertex element is
  bool ended = false;
  while (!ended) {
    if (!lines.next(line)) throw Error("PLY header ends before end_header", where);
    const std::string at = where + ":" + std::to_string(lines.line_no);
    std::string_view rest = line;
    const std::string key(next_word(rest));
    const std::vector<std::string> w = words_of(rest);
    if (key == "end_header") ended = true;
    else if (key.empty() || key == "comment" || key == "obj_info") continue;
    else if (key == "format") {
      if (w.size() != 2 || w[1] != "1.0") throw Error("unsupported PLY format line '" + line + "'", at);
      format = w[0];
    } else if (key == "element") {
      uint64_t n = 0;
      if (w.size() != 2 || !parse_unsigned(w[1], n)) throw Error("malformed PLY element line '" + line + "'", at);
      if (w[0] == "vertex") {
        if (state != Before) throw Error("a second vertex element", at);
        state = InVertex, vertices = n;
      } else if (state == InVertex) state = After;
      else if (state == Before && n > 0)
        throw Error("element '" + w[0] + "' has data before the vertices (the vertex element must come first)", at);
    } else if (key == "property") {
      if (state != InVertex) continue;  // of another element: ignored
      Field f;
      if (!w.empty() && w[0] == "list") throw Error("the vertex element has a list property", at);
      if (w.size() != 2 || !ply_type(w[0], f.kind, f.size)) throw Error("malformed PLY property line '" + line + "'", at);
      f.name = w[1];
      f.target = target_of(f.name);
      layout.fields.push_back(f);
    } else throw Error("unknown PLY header line '" + key + "'", at);
  }
  if (state == Before) throw Error("PLY file has no vertex element", where);
  finish_layout(layout, where);
  const bool exact = state == InVertex;  // nothing may follow the vertices
  const std::string_view body = std::string_view(text).substr(lines.pos);
  if (format == "ascii") return read_ascii(layout, body, vertices, exact, lines.line_no + 1, where);
  if (format != "binary_little_endian" && format != "binary_big_endian")
    throw Error("unsupported PLY format '" + format + "'", where);
  layout.little_endian = format == "binary_little_endian";
  return read_binary(layout, body, vertices, exact, where);
}

}  // namespace sensorcl
