#pragma once
// JsonObject: strict reading of one JSON object of a scenario or rig file.
//
// Every read names its key and checks its type and range; finish() then
// rejects every key that was not read, so nothing in a file is silently
// ignored. Errors are sensorcl::Error with where = "<file>: <JSON pointer>"
// (e.g. "rigs/sedan.json: /sensors/2/timing/rate_hz") and a reason that
// says what was expected and what was found.
//
// Each object has a kind, the name of its definition in
// schema/sensorcl-1.schema.json ($defs/<kind>). Every key a reader asks for
// is logged under its kind (asked_keys()), whether the file has it or not,
// so a test can hold the parser and the schema to the same keys both ways.
// Internal to the scenario layer (nlohmann-json is not part of the API).
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl::scenario {

using Json = nlohmann::json;

// A closed interval check on a number; `open_min` excludes min.
// Unbounded sides stop at kFloatRange: most parameters end up as floats,
// and a larger value would become infinite there (a 4e50 m box).
inline constexpr double kFloatRange = 3.4e38;
struct Bounds {
  double min = -kFloatRange, max = kFloatRange;
  bool open_min = false;
  static Bounds positive() { return {0.0, kFloatRange, true}; }
  static Bounds non_negative() { return {0.0, kFloatRange, false}; }
  static Bounds between(double lo, double hi) { return {lo, hi, false}; }
};

class JsonObject {
public:
  // `value` must be an object (else Error at `pointer`).
  JsonObject(const Json& value, std::string file, std::string pointer, std::string kind);

  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }
  const std::string& kind() const { return kind_; }
  const Json& json() const { return *value_; }
  bool has(std::string_view key);  // logs the key as asked
  // "<file>: <pointer>/<key>", as errors name it.
  std::string where(std::string_view key = {}) const;
  [[noreturn]] void fail(std::string_view key, const std::string& reason) const;

  // Optional values: leave `out` as it is (the C++ default) when absent.
  void read(std::string_view key, double& out, Bounds bounds = {});
  void read(std::string_view key, uint32_t& out, uint64_t min = 0, uint64_t max = UINT32_MAX);
  void read(std::string_view key, uint64_t& out);
  void read(std::string_view key, int& out, int min, int max);
  void read(std::string_view key, bool& out);
  void read(std::string_view key, std::string& out);
  void read(std::string_view key, Eigen::Vector3d& out, Bounds bounds = {});
  void read(std::string_view key, std::vector<double>& out, Bounds bounds = {});
  // Degrees in the file, radians in `out`.
  void read_degrees(std::string_view key, double& out_rad, Bounds bounds_deg = {});
  // One of `names` (the index into names).
  template <class E>
  void read_enum(std::string_view key, E& out, const std::vector<std::pair<std::string, E>>& names) {
    std::string text;
    if (!present(key)) return;
    read(key, text);
    for (const auto& [name, value] : names)
      if (name == text) {
        out = value;
        return;
      }
    fail(key, "unknown value \"" + text + "\" (one of: " + join_names(names) + ")");
  }

  // Nested objects and arrays; nullopt / empty when absent.
  std::optional<JsonObject> object(std::string_view key, const std::string& kind);
  // An array of objects of `kind`.
  std::vector<JsonObject> objects(std::string_view key, const std::string& kind);
  // The raw value (for values of several shapes); null when absent.
  const Json* raw(std::string_view key);

  // Throws for the first key that no read asked for.
  void finish() const;

private:
  bool present(std::string_view key);
  const Json& value(std::string_view key) const { return value_->at(std::string(key)); }
  template <class E>
  static std::string join_names(const std::vector<std::pair<std::string, E>>& names) {
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : ", ") + n.first;
    return s;
  }

  const Json* value_;
  std::string file_, pointer_, kind_;
  std::set<std::string> read_;
};

// What the readers asked for so far in this process, by kind.
std::map<std::string, std::set<std::string>> asked_keys();

// Parses JSON text; a syntax error throws Error naming the file, line and column.
Json parse_json(const std::string& text, const std::string& file);
// Reads and parses a file (Error if missing or unreadable).
Json read_json_file(const std::string& path);

// The JSON type of a value, for messages ("number", "string", ...).
std::string json_type_name(const Json& value);

}  // namespace sensorcl::scenario
