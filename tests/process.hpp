#pragma once
// Running the project's executables from tests as a user would: real
// processes in a temporary directory, exit code and output captured.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support.hpp"

namespace sensorcl::test {

inline std::filesystem::path tool(const std::string& name) { return std::filesystem::path(SENSORCL_BIN_DIR) / name; }

// `s` quoted for /bin/sh.
inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
inline std::string quote(const std::filesystem::path& p) { return quote(p.string()); }

inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

struct ProcessResult {
  int code = -1;  // exit status, or -1 when the process did not exit normally
  std::string out, err;
};

// Runs `args` (already quoted) in `dir`, capturing stdout and stderr.
inline ProcessResult run_process(const TempDir& dir, const std::string& args) {
  const std::filesystem::path out = dir / "_stdout", err = dir / "_stderr";
  const std::string command =
      "cd " + quote(dir.path) + " && " + args + " >" + quote(out) + " 2>" + quote(err) + " </dev/null";
  const int status = std::system(command.c_str());
  ProcessResult r;
  if (status != -1 && WIFEXITED(status)) r.code = WEXITSTATUS(status);
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace sensorcl::test
