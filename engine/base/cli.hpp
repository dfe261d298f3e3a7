#pragma once
// Tiny command-line parser shared by the samples, tools and the benchmark
// runner, so they all behave alike: --help prints usage and exits 0; a usage
// error prints one line "<program>: <reason>" to stderr and exits 2; a
// runtime error (run()) prints one line and exits 1. Every numeric option has
// bounds, checked here, so no tool converts NaN, infinity, a negative count
// or 1e300 into a loop bound.
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl::cli {

// Inclusive bounds of a numeric option's value.
template <class T>
struct Range {
  T min, max;
};
// Spelled out for compilers without aggregate deduction (clang < 17).
template <class T>
Range(T, T) -> Range<T>;
// Seeds take any 64-bit value, but not "-1" (which would wrap to 2^64 - 1).
inline constexpr Range<uint64_t> kAnySeed{0, std::numeric_limits<uint64_t>::max()};

class CommandLine {
public:
  CommandLine(std::string program, std::string summary)
      : program_(std::move(program)), summary_(std::move(summary)) {}

  void flag(const std::string& name, const std::string& help, bool* out) {
    options_.push_back({name, "", help, [out](const std::string&) { *out = true; }, false});
  }
  void option(const std::string& name, const std::string& metavar, const std::string& help, std::string* out) {
    options_.push_back({name, metavar, help, [out](const std::string& v) { *out = v; }, true});
  }
  // A number within `range`; anything else (not a number, NaN, infinite,
  // out of range, a sign on an unsigned option) is a usage error.
  template <class T>
    requires std::is_arithmetic_v<T>
  void option(const std::string& name, const std::string& metavar, const std::string& help, T* out,
              Range<T> range) {
    options_.push_back(
        {name, metavar, help, [this, name, out, range](const std::string& v) { *out = number(name, v, range); }, true});
  }
  // Positional arguments, in order; `required` of them must be given.
  void positional(const std::string& metavar, const std::string& help, std::string* out, bool required = true) {
    positionals_.push_back({metavar, help, out, required});
  }

  void parse(int argc, char** argv) {
    size_t next_positional = 0;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--help" || arg == "-h") {
        std::cout << usage();
        std::exit(0);
      }
      if (arg.rfind("--", 0) == 0) {
        const auto eq = arg.find('=');
        const std::string name = arg.substr(0, eq);
        const Option* opt = find(name);
        if (!opt) fail("unknown option " + name + " (see --help)");
        given_.push_back(name);
        if (!opt->takes_value) {
          opt->apply("");
          continue;
        }
        std::string value;
        if (eq != std::string::npos) value = arg.substr(eq + 1);
        else if (i + 1 < argc) value = argv[++i];
        else fail("option " + name + " needs a value");
        opt->apply(value);
        continue;
      }
      if (next_positional >= positionals_.size()) fail("unexpected argument '" + arg + "' (see --help)");
      *positionals_[next_positional++].out = arg;
    }
    for (size_t p = next_positional; p < positionals_.size(); ++p)
      if (positionals_[p].required) fail("missing argument " + positionals_[p].metavar + " (see --help)");
  }

  // Whether the option appeared on the command line (after parse()).
  bool given(const std::string& name) const {
    for (const auto& g : given_)
      if (g == name) return true;
    return false;
  }

  [[noreturn]] void fail(const std::string& reason) const {
    std::cerr << program_ << ": " << reason << "\n";
    std::exit(2);
  }

  // Runs `check`; a sensorcl::Error from it is a usage error about `options`
  // (for checks that need the library, e.g. whether a lens fits the image).
  void require(const std::string& options, const std::function<void()>& check) const {
    try {
      check();
    } catch (const Error& e) {
      fail(options + ": " + e.what());
    }
  }

  // Runs the tool's work and returns its exit status: any exception becomes
  // one line "<program>: <what>" on stderr and status 1, so nothing escapes
  // main (a std::filesystem::filesystem_error would abort the process).
  int run(const std::function<int()>& work) const {
    try {
      return work();
    } catch (const std::exception& e) {
      std::fflush(stdout);
      std::cerr << program_ << ": " << e.what() << "\n";
      return 1;
    }
  }

  std::string usage() const {
    std::ostringstream s;
    s << "usage: " << program_ << " [options]";
    for (const auto& p : positionals_) s << (p.required ? " " : " [") << p.metavar << (p.required ? "" : "]");
    s << "\n\n" << summary_ << "\n\n";
    for (const auto& p : positionals_) s << "  " << pad(p.metavar) << p.help << "\n";
    for (const auto& o : options_) s << "  " << pad(o.name + (o.metavar.empty() ? "" : " " + o.metavar)) << o.help << "\n";
    s << "  " << pad("--help") << "show this help and exit\n";
    return s.str();
  }

private:
  struct Option {
    std::string name, metavar, help;
    std::function<void(const std::string&)> apply;
    bool takes_value;
  };
  struct Positional {
    std::string metavar, help;
    std::string* out;
    bool required;
  };

  static std::string pad(const std::string& s) { return s.size() < 24 ? s + std::string(24 - s.size(), ' ') : s + "  "; }

  const Option* find(const std::string& name) const {
    for (const auto& o : options_)
      if (o.name == name) return &o;
    return nullptr;
  }

  template <class T>
  T number(const std::string& name, const std::string& v, Range<T> range) const {
    T value{};
    const char* end = v.data() + v.size();
    const auto [stop, ec] = std::from_chars(v.data(), end, value);
    const bool finite = ec == std::errc() && stop == end && !v.empty() && std::isfinite(static_cast<double>(value));
    if (!finite || value < range.min || value > range.max)
      fail("option " + name + " expects a number from " + text(range.min) + " to " + text(range.max) + ", got '" + v +
           "'");
    return value;
  }
  template <class T>
  static std::string text(T v) {
    std::ostringstream s;
    s << v;
    return s.str();
  }

  std::string program_, summary_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
  std::vector<std::string> given_;
};

// Creates the --out directory (and its parents); an Error naming it if that
// fails, e.g. when a parent is a regular file.
inline std::filesystem::path output_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error("cannot create output directory: " + ec.message(), dir.string());
  return dir;
}

// A text file written through <<, every write checked: an Error naming the
// file when it cannot be opened or a write fails. close() must be called to
// learn whether the last buffered bytes reached the disk.
class OutputFile {
public:
  explicit OutputFile(std::filesystem::path path) : path_(std::move(path)) {
    out_.open(path_, std::ios::binary | std::ios::trunc);
    if (!out_) throw Error("cannot open for writing", path_.string());
  }
  template <class T>
  OutputFile& operator<<(const T& value) {
    out_ << value;
    if (!out_) throw Error("cannot write", path_.string());
    return *this;
  }
  void close() {
    out_.close();
    if (!out_) throw Error("cannot write", path_.string());
  }

private:
  std::filesystem::path path_;
  std::ofstream out_;
};

}  // namespace sensorcl::cli
