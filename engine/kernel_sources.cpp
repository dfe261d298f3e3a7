#include "sensorcl/engine/kernel_sources.hpp"

#include <set>
#include <sstream>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

std::string_view find_embedded(std::string_view name) {
  for (const auto& f : detail::embedded_kernel_files())
    if (f.name == name) return f.content;
  throw Error("no embedded kernel source named '" + std::string(name) + "'", "kernel_source");
}

// Quoted includes are resolved against the embedded files so that programs
// build from memory; a `#line` keeps device compiler messages pointing at the
// right file and line.
void expand_text(std::string_view name, std::string_view text, std::set<std::string, std::less<>>& seen,
                 std::string& out);

void expand(std::string_view name, std::set<std::string, std::less<>>& seen, std::string& out) {
  if (seen.count(name)) return;
  seen.emplace(name);
  expand_text(name, find_embedded(name), seen, out);
}

void expand_text(std::string_view name, std::string_view text, std::set<std::string, std::less<>>& seen,
                 std::string& out) {
  std::istringstream in{std::string(text)};
  std::string line;
  int number = 0;
  out += "#line 1 \"" + std::string(name) + "\"\n";
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find_first_not_of(" \t");
    if (hash != std::string::npos && line.compare(hash, 8, "#include") == 0) {
      const auto open = line.find('"');
      const auto close = open == std::string::npos ? open : line.find('"', open + 1);
      if (close != std::string::npos) {
        expand(std::string_view(line).substr(open + 1, close - open - 1), seen, out);
        out += "#line " + std::to_string(number + 1) + " \"" + std::string(name) + "\"\n";
        continue;
      }
    }
    out += line;
    out += '\n';
  }
}

}  // namespace

std::string kernel_source(std::string_view name) {
  std::set<std::string, std::less<>> seen;
  std::string out;
  expand(name, seen, out);
  return out;
}

std::string expand_kernel_text(std::string_view name, std::string_view text) {
  std::set<std::string, std::less<>> seen;
  std::string out;
  expand_text(name, text, seen, out);
  return out;
}

std::vector<std::string> kernel_source_names() {
  std::vector<std::string> names;
  for (const auto& f : detail::embedded_kernel_files()) names.emplace_back(f.name);
  return names;
}

}  // namespace sensorcl
