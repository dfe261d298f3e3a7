// The README's library example is samples/downstream/main.cpp's main()
// between its "README begin" and "README end" lines (the package test builds
// and runs that program), so the README shows code that runs.
#include <doctest/doctest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The lines strictly between the markers, with `indent` leading spaces removed.
std::string between(const std::string& text, const std::string& begin, const std::string& end, size_t indent) {
  const size_t a = text.find(begin), b = text.find(end);
  if (a == std::string::npos || b == std::string::npos || b < a) return "";
  std::istringstream lines(text.substr(text.find('\n', a) + 1, text.rfind('\n', b) - text.find('\n', a)));
  std::string line, out;
  while (std::getline(lines, line)) out += (line.compare(0, indent, std::string(indent, ' ')) == 0 ? line.substr(indent) : line) + '\n';
  return out;
}

}  // namespace

TEST_CASE("readme: the library example is samples/downstream/main.cpp") {
  const std::string main_cpp = read_text(SENSORCL_SOURCE_DIR "/samples/downstream/main.cpp");
  const std::string readme = read_text(SENSORCL_SOURCE_DIR "/README.md");
  const std::string example = between(main_cpp, "// README begin", "// README end", 4);
  REQUIRE(example.size() > 1000);
  const size_t heading = readme.find("## Using SensorCL in your project");
  REQUIRE(heading != std::string::npos);
  const size_t block = readme.find("```cpp\n", heading);
  REQUIRE(block != std::string::npos);
  const size_t start = block + 7;
  const std::string shown = readme.substr(start, readme.find("```\n", start) - start);
  CHECK(shown == example);
}
