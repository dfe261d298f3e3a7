// The library's layers include only downwards:
//
//   engine/base  errors, logging, image files, small utilities: the standard library only
//   scene        meshes, mesh files, scenes: base and the shared kernel headers
//   engine       devices, dynamics, the manager: base, kernels and scene
//   sensors      one sensor per file, their files: everything above
//
// and nothing of the library includes tests/, bench/ or samples/; bench/
// includes no sample. Checked on the source files themselves.
#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = SENSORCL_SOURCE_DIR;

// The layer of a path under the source root ("engine/base/error.hpp" -> "base").
std::string layer_of(const std::string& relative) {
  if (relative.rfind("engine/base/", 0) == 0) return "base";
  if (relative.rfind("engine/include/", 0) == 0) return "umbrella";
  const auto slash = relative.find('/');
  return slash == std::string::npos ? "" : relative.substr(0, slash);
}

// Quoted includes of a file, as paths under the source root.
std::vector<std::string> includes_of(const fs::path& file) {
  static const std::regex include_line(R"re(^\s*#\s*include\s+"([^"]+)")re");
  std::vector<std::string> found;
  std::ifstream in(file);
  std::string line;
  std::smatch m;
  while (std::getline(in, line)) {
    if (!std::regex_search(line, m, include_line)) continue;
    std::string target = m[1];
    if (target.rfind("sensorcl/", 0) == 0) target = target.substr(9);
    found.push_back(target);
  }
  return found;
}

std::vector<fs::path> sources_under(const std::string& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(kRoot / dir)) {
    const auto ext = entry.path().extension();
    if (entry.is_regular_file() && (ext == ".hpp" || ext == ".cpp" || ext == ".h")) files.push_back(entry.path());
  }
  return files;
}

}  // namespace

TEST_CASE("layering: every library file includes only its own layer and the ones below") {
  const std::map<std::string, std::set<std::string>> allowed = {
      {"base", {"base"}},
      {"scene", {"base", "kernels", "scene"}},
      {"engine", {"base", "kernels", "scene", "engine"}},
      {"sensors", {"base", "kernels", "scene", "engine", "sensors"}},
  };
  int checked = 0;
  for (const std::string dir : {"engine", "scene", "sensors"}) {
    for (const auto& file : sources_under(dir)) {
      const std::string relative = fs::relative(file, kRoot).generic_string();
      const std::string layer = layer_of(relative);
      if (layer == "umbrella") continue;
      for (const auto& target : includes_of(file)) {
        if (target.find('/') == std::string::npos) continue;  // version.hpp, a header beside it
        const std::string to = layer_of(target);
        INFO(relative << " includes " << target);
        CHECK(allowed.at(layer).count(to) == 1);
        ++checked;
      }
    }
  }
  CHECK(checked > 100);  // the scan found the includes
}

TEST_CASE("layering: bench/ includes no sample") {
  for (const auto& file : sources_under("bench"))
    for (const auto& target : includes_of(file)) {
      INFO(file.string() << " includes " << target);
      CHECK(target.rfind("samples/", 0) != 0);
    }
}
