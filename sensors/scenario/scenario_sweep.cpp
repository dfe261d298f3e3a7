// The variants of a sweep and their resolved scenario files
// (sensors/scenario/scenario_sweep.hpp).
#include "sensorcl/sensors/scenario/scenario_sweep.hpp"

#include <charconv>
#include <cstdio>
#include <fstream>

#include "sensorcl/sensors/scenario/json_reader.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/version.hpp"

namespace sensorcl {

namespace fs = std::filesystem;
using scenario::Json;

namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t i = 0; i <= text.size(); ++i)
    if (i == text.size() || text[i] == sep) {
      parts.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  return parts;
}

bool parse_index(const std::string& s, size_t& out) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

// The value as JSON, or as a string when it is not JSON.
Json value_of(const std::string& text) {
  Json v = Json::parse(text, nullptr, false);
  return v.is_discarded() ? Json(text) : v;
}

void set_key(Json& root, const std::string& key, const std::string& value, const std::string& where) {
  Json* node = &root;
  const std::vector<std::string> parts = split(key, '.');
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& part = parts[i];
    const bool last = i + 1 == parts.size();
    size_t index = 0;
    if (node->is_array()) {
      if (!parse_index(part, index) || index >= node->size())
        throw Error("\"" + part + "\" in \"" + key + "\" is not an index of an array of " +
                        std::to_string(node->size()),
                    where);
      node = &(*node)[index];
    } else if (node->is_object() || node->is_null()) {
      if (part.empty()) throw Error("empty name in \"" + key + "\"", where);
      node = &(*node)[part];
    } else {
      throw Error("\"" + key + "\" goes through a " + scenario::json_type_name(*node) + " at \"" + part + "\"", where);
    }
    if (last) *node = value_of(value);
  }
}

// A file name of the scenario (relative to its folder) as seen from `dir`.
std::string from(const fs::path& scenario_folder, const std::string& name, const fs::path& dir) {
  const fs::path target = fs::weakly_canonical(fs::absolute(scenario_folder / name));
  return target.lexically_relative(fs::weakly_canonical(fs::absolute(dir))).generic_string();
}

void rebase_files(Json& s, const fs::path& folder, const fs::path& dir) {
  if (s.contains("scene") && s["scene"].is_object() && s["scene"].contains("objects") &&
      s["scene"]["objects"].is_array())
    for (Json& o : s["scene"]["objects"])
      if (o.is_object() && o.contains("mesh") && o["mesh"].is_object() && o["mesh"].contains("file") &&
          o["mesh"]["file"].is_string())
        o["mesh"]["file"] = from(folder, o["mesh"]["file"].get<std::string>(), dir);
  if (s.contains("bodies") && s["bodies"].is_array())
    for (Json& b : s["bodies"])
      if (b.is_object() && b.contains("replay_csv") && b["replay_csv"].is_string())
        b["replay_csv"] = from(folder, b["replay_csv"].get<std::string>(), dir);
  if (s.contains("rig") && s["rig"].is_string()) s["rig"] = from(folder, s["rig"].get<std::string>(), dir);
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out.flush()) throw Error("cannot write", path.string());
}

}  // namespace

SweepSetting parse_sweep_setting(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) throw Error("expected KEY=VALUE[|VALUE...], got \"" + text + "\"", "--set");
  SweepSetting s{text.substr(0, eq), split(text.substr(eq + 1), '|')};
  for (const std::string& v : s.values)
    if (v.empty()) throw Error("an empty value in \"" + text + "\"", "--set");
  return s;
}

std::pair<uint64_t, uint64_t> parse_seed_range(const std::string& text) {
  const size_t dots = text.find("..");
  const std::string a = text.substr(0, dots), b = dots == std::string::npos ? a : text.substr(dots + 2);
  uint64_t first = 0, last = 0;
  const auto number = [](const std::string& s, uint64_t& out) {
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return !s.empty() && ec == std::errc() && end == s.data() + s.size();
  };
  if (!number(a, first) || !number(b, last)) throw Error("expected A..B (decimal seeds), got \"" + text + "\"", "--seeds");
  if (last < first) throw Error("the last seed " + b + " is below the first " + a, "--seeds");
  if (last - first >= 1000000) throw Error("more than a million seeds", "--seeds");
  return {first, last};
}

std::string SweepVariant::folder() const {
  char name[32];
  std::snprintf(name, sizeof name, "variant-%04zu", index);
  return name;
}

std::vector<SweepVariant> sweep_variants(uint64_t first_seed, uint64_t last_seed,
                                         const std::vector<SweepSetting>& settings) {
  size_t combinations = 1;
  for (const SweepSetting& s : settings) {
    combinations *= s.values.size();
    if (combinations > 1000000) throw Error("more than a million combinations of settings", "--set");
  }
  std::vector<SweepVariant> out;
  for (uint64_t seed = first_seed;; ++seed) {
    for (size_t c = 0; c < combinations; ++c) {
      SweepVariant v{out.size(), seed, {}};
      size_t rest = c;  // mixed radix, the last setting fastest
      std::vector<std::pair<std::string, std::string>> chosen(settings.size());
      for (size_t i = settings.size(); i-- > 0;) {
        chosen[i] = {settings[i].key, settings[i].values[rest % settings[i].values.size()]};
        rest /= settings[i].values.size();
      }
      v.settings = std::move(chosen);
      out.push_back(std::move(v));
    }
    if (seed == last_seed) break;
  }
  return out;
}

fs::path write_sweep_variant(const fs::path& scenario_file, const SweepRunOptions& options,
                             const SweepVariant& variant, const fs::path& dir) {
  const fs::path folder = dir / variant.folder();
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw Error("cannot create the folder: " + ec.message(), folder.string());
  Json s = scenario::read_json_file(scenario_file.string());
  const fs::path scenario_folder = scenario_file.has_parent_path() ? scenario_file.parent_path() : fs::path(".");
  rebase_files(s, scenario_folder, folder);
  if (!options.rig.empty()) s["rig"] = from(fs::current_path(), options.rig.string(), folder);
  Json record = Json::object();
  Json settings = Json::object();
  for (const auto& [key, value] : variant.settings) {
    set_key(s, key, value, "--set " + key);
    settings[key] = value_of(value);
  }
  if (!s.contains("run") || !s["run"].is_object()) s["run"] = Json::object();
  s["run"]["seed"] = variant.seed;
  if (options.seconds > 0) s["run"]["duration_s"] = options.seconds;
  if (options.devices >= 0) s["run"]["devices"] = options.devices;
  if (!options.formats.empty()) s["run"]["formats"] = options.formats;
  s["run"].erase("out");  // the folder is the output
  write_text(folder / "scenario.json", s.dump(1) + "\n");
  record["index"] = variant.index;
  record["seed"] = variant.seed;
  record["settings"] = settings;
  record["scenario"] = fs::absolute(scenario_file).lexically_normal().generic_string();
  record["sensorcl_version"] = version();
  record["sensorcl_commit"] = source_commit();
  record["rerun"] = "sensorcl run scenario.json --out .";
  write_text(folder / "variant.json", record.dump(1) + "\n");
  return folder;
}

}  // namespace sensorcl
