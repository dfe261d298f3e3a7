#pragma once
// Plots through gnuplot, shared by the samples and the benchmark runner:
// each writes a gnuplot script next to its CSV and runs it there.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl::plot {

// A path quoted for /bin/sh.
inline std::string quoted(const std::filesystem::path& p) {
  std::string q = "'";
  for (char c : p.string()) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

inline void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw Error("cannot write", path.string());
}

inline bool have_gnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

// Runs gnuplot on `script` inside `dir`; true on success.
inline bool run_gnuplot(const std::filesystem::path& dir, const std::string& script) {
  const std::string cmd = "cd " + quoted(dir) + " && gnuplot " + script + " 2>&1";
  return std::system(cmd.c_str()) == 0;
}

}  // namespace sensorcl::plot
