#include "sensorcl/sensors/scenario/json_reader.hpp"

#include <cmath>
#include <fstream>
#include <mutex>
#include <sstream>

namespace sensorcl::scenario {

namespace {

std::mutex g_asked_mutex;
std::map<std::string, std::set<std::string>> g_asked;

void log_asked(const std::string& kind, std::string_view key) {
  std::lock_guard lock(g_asked_mutex);
  g_asked[kind].insert(std::string(key));
}

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

// What `v` should have been.
std::string bounds_text(const Bounds& b, double v) {
  if (std::abs(v) > kFloatRange && std::isfinite(v)) return "within +-" + number_text(kFloatRange) + " (a float's range)";
  if (b.max >= kFloatRange) return (b.open_min ? "> " : ">= ") + number_text(b.min);
  if (b.min <= -kFloatRange) return "<= " + number_text(b.max);
  return std::string("in ") + (b.open_min ? "(" : "[") + number_text(b.min) + ", " + number_text(b.max) + "]";
}

bool within(double v, const Bounds& b) {
  return std::isfinite(v) && (b.open_min ? v > b.min : v >= b.min) && v <= b.max;
}

// Line and column (1-based) of byte `offset` of `text`.
std::pair<size_t, size_t> line_and_column(const std::string& text, size_t offset) {
  size_t line = 1, column = 1;
  for (size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return {line, column};
}

// A JSON pointer token: '~' and '/' escaped (RFC 6901).
std::string pointer_token(std::string_view key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

}  // namespace

std::string json_type_name(const Json& value) {
  if (value.is_number_integer() || value.is_number_unsigned()) return "integer";
  if (value.is_number()) return "number";
  return value.type_name();
}

JsonObject::JsonObject(const Json& value, std::string file, std::string pointer, std::string kind)
    : value_(&value), file_(std::move(file)), pointer_(std::move(pointer)), kind_(std::move(kind)) {
  if (!value.is_object())
    throw Error("expected an object (" + kind_ + "), found " + json_type_name(value), where());
}

std::string JsonObject::where(std::string_view key) const {
  std::string p = pointer_;
  if (!key.empty()) p += "/" + pointer_token(key);
  if (p.empty()) p = "/";
  std::string out = file_;
  out.append(": ").append(p);
  return out;
}

void JsonObject::fail(std::string_view key, const std::string& reason) const { throw Error(reason, where(key)); }

bool JsonObject::has(std::string_view key) { return present(key); }

bool JsonObject::present(std::string_view key) {
  log_asked(kind_, key);
  read_.insert(std::string(key));
  return value_->contains(std::string(key));
}

void JsonObject::read(std::string_view key, double& out, Bounds bounds) {
  if (!present(key)) return;
  const Json& v = value(key);
  if (!v.is_number()) fail(key, "expected a number, found " + json_type_name(v));
  const double d = v.get<double>();
  if (!within(d, bounds)) fail(key, "must be " + bounds_text(bounds, d) + " (got " + number_text(d) + ")");
  out = d;
}

void JsonObject::read(std::string_view key, uint32_t& out, uint64_t min, uint64_t max) {
  uint64_t v = out;
  if (!present(key)) return;
  read(key, v);
  if (v < min || v > max)
    fail(key, "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "] (got " +
                  std::to_string(v) + ")");
  out = static_cast<uint32_t>(v);
}

void JsonObject::read(std::string_view key, uint64_t& out) {
  if (!present(key)) return;
  const Json& v = value(key);
  if (v.is_number_unsigned()) {
    out = v.get<uint64_t>();
    return;
  }
  if (v.is_number_integer()) fail(key, "must be >= 0 (got " + std::to_string(v.get<int64_t>()) + ")");
  fail(key, "expected a non-negative integer, found " + json_type_name(v));
}

void JsonObject::read(std::string_view key, int& out, int min, int max) {
  if (!present(key)) return;
  const Json& v = value(key);
  if (!v.is_number_integer()) fail(key, "expected an integer, found " + json_type_name(v));
  const int64_t i = v.get<int64_t>();
  if (i < min || i > max)
    fail(key, "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "] (got " +
                  std::to_string(i) + ")");
  out = static_cast<int>(i);
}

void JsonObject::read(std::string_view key, bool& out) {
  if (!present(key)) return;
  const Json& v = value(key);
  if (!v.is_boolean()) fail(key, "expected true or false, found " + json_type_name(v));
  out = v.get<bool>();
}

void JsonObject::read(std::string_view key, std::string& out) {
  if (!present(key)) return;
  const Json& v = value(key);
  if (!v.is_string()) fail(key, "expected a string, found " + json_type_name(v));
  out = v.get<std::string>();
}

void JsonObject::read(std::string_view key, std::vector<double>& out, Bounds bounds) {
  if (!present(key)) return;
  const Json& v = value(key);
  if (!v.is_array()) fail(key, "expected an array of numbers, found " + json_type_name(v));
  std::vector<double> values;
  for (size_t i = 0; i < v.size(); ++i) {
    const std::string item = where(key) + "/" + std::to_string(i);  // an index, not a key to escape
    if (!v[i].is_number()) throw Error("expected a number, found " + json_type_name(v[i]), item);
    const double d = v[i].get<double>();
    if (!within(d, bounds)) throw Error("must be " + bounds_text(bounds, d) + " (got " + number_text(d) + ")", item);
    values.push_back(d);
  }
  out = std::move(values);
}

void JsonObject::read(std::string_view key, Eigen::Vector3d& out, Bounds bounds) {
  if (!present(key)) return;
  std::vector<double> v;
  read(key, v, bounds);
  if (v.size() != 3) fail(key, "expected 3 numbers, found " + std::to_string(v.size()));
  out = {v[0], v[1], v[2]};
}

void JsonObject::read_degrees(std::string_view key, double& out_rad, Bounds bounds_deg) {
  double deg = out_rad * 180.0 / M_PI;
  if (!present(key)) return;
  read(key, deg, bounds_deg);
  out_rad = deg * M_PI / 180.0;
}

std::optional<JsonObject> JsonObject::object(std::string_view key, const std::string& kind) {
  if (!present(key)) return std::nullopt;
  return JsonObject(value(key), file_, pointer_ + "/" + pointer_token(key), kind);
}

std::vector<JsonObject> JsonObject::objects(std::string_view key, const std::string& kind) {
  std::vector<JsonObject> out;
  if (!present(key)) return out;
  const Json& v = value(key);
  if (!v.is_array()) fail(key, "expected an array of objects (" + kind + "), found " + json_type_name(v));
  for (size_t i = 0; i < v.size(); ++i)
    out.emplace_back(v[i], file_, pointer_ + "/" + pointer_token(key) + "/" + std::to_string(i), kind);
  return out;
}

const Json* JsonObject::raw(std::string_view key) {
  if (!present(key)) return nullptr;
  return &value(key);
}

void JsonObject::finish() const {
  for (const auto& item : value_->items())
    if (!read_.count(item.key()))
      fail(item.key(), "unknown key \"" + item.key() + "\" in " + kind_ + " (see schema/sensorcl-1.schema.json)");
}

std::map<std::string, std::set<std::string>> asked_keys() {
  std::lock_guard lock(g_asked_mutex);
  return g_asked;
}

Json parse_json(const std::string& text, const std::string& file) {
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    const auto [line, column] = line_and_column(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string reason = e.what();
    // nlohmann's message is "[json.exception.parse_error.101] parse error at line L, column C: ..."
    const auto colon = reason.find(": ");
    if (colon != std::string::npos) reason = reason.substr(colon + 2);
    throw Error("malformed JSON: " + reason, file + ":" + std::to_string(line) + ":" + std::to_string(column));
  } catch (const Json::out_of_range& e) {
    // A number beyond double ("1e999"): nlohmann gives no position, but
    // names the token ("number overflow parsing '1e999'"); its first
    // occurrence is where the parser stopped.
    std::string reason = e.what();
    const auto open = reason.find('\''), close = reason.rfind('\'');
    const auto colon = reason.find("] ");
    if (colon != std::string::npos) reason = reason.substr(colon + 2);
    std::string where = file;
    if (open != std::string::npos && close > open) {
      const auto at = text.find(std::string(e.what()).substr(open + 1, close - open - 1));
      if (at != std::string::npos) {
        const auto [line, column] = line_and_column(text, at);
        where += ":" + std::to_string(line) + ":" + std::to_string(column);
      }
    }
    throw Error("malformed JSON: " + reason, where);
  }
}

Json read_json_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open file", path);
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error("cannot read file", path);
  return parse_json(text.str(), path);
}

}  // namespace sensorcl::scenario
