#pragma once
// Command-line helpers shared by the samples, tools and the benchmark runner,
// over CLI11 (<CLI/CLI.hpp>, Debian libcli11-dev; executables link
// CLI11::CLI11, see sensorcl_executable() in CMakeLists.txt). Not installed:
// a tool helper, like plot.hpp (cmake/install.cmake).
//
// Every executable behaves alike: --help (-h) prints usage to stdout and exits
// 0; a usage error prints one line "<program>: <reason>" to stderr and exits
// 2; a runtime error in run() prints one line and exits 1.
//
// Numbers are parsed here, not by CLI11: CLI11 2.1.2 on its own takes
// "--seed -1" into a uint64_t as 2^64 - 1, "18446744073709551616" as 2^64 - 1,
// "0x10" and "010" as hex and octal, " 5" with its space, and CLI::Range lets
// "nan" through (no comparison is true for it). add_number() takes exactly
// what std::from_chars takes whole (decimal, no '+', no sign for unsigned),
// finite and within its Range, and anything else is a usage error naming the
// option.
//
// CommandLine is the small interface the tools use (options bound to
// variables, positionals, require(), run()); it is a thin wrapper over a
// CLI::App, reachable through app(). A program with subcommands can use
// CLI::App directly with apply_style(), add_number() and parse_or_exit(),
// which apply the same help layout and exit rules to every subcommand.
#include <CLI/CLI.hpp>

#include <algorithm>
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
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl::cli {

// A usage error outside parsing: flushes stdout, prints one line
// "<program>: <reason>" to stderr and exits 2.
[[noreturn]] inline void usage_error(const std::string& program, const std::string& reason) {
  std::fflush(stdout);
  std::cerr << program << ": " << reason << std::endl;
  std::exit(2);
}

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

namespace detail {

template <class T>
std::string text(T v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// `v` as a T if std::from_chars takes all of it and the value is finite.
template <class T>
bool parse_number(const std::string& v, T& value) {
  const char* end = v.data() + v.size();
  const auto [stop, ec] = std::from_chars(v.data(), end, value);
  return ec == std::errc() && stop == end && !v.empty() && std::isfinite(static_cast<double>(value));
}

// "  NAME                    help", the help's later lines indented alike.
inline std::string help_row(const std::string& name, const std::string& help) {
  constexpr size_t kColumn = 24;
  std::string row = "  " + name + (name.size() < kColumn ? std::string(kColumn - name.size(), ' ') : "  ");
  for (char c : help) row += c == '\n' ? "\n  " + std::string(kColumn, ' ') : std::string(1, c);
  return row + "\n";
}

}  // namespace detail

// The help layout of SensorCL's tools:
//   usage: <program> [options] POSITIONAL [OPTIONAL] [COMMAND]
//   <blank> <description> <blank>
//   one row per positional, option (with its metavar) and subcommand.
class HelpFormatter : public CLI::Formatter {
public:
  std::string make_help(const CLI::App* app, std::string name, CLI::AppFormatMode) const override {
    std::vector<const CLI::Option*> positionals, options;
    for (const CLI::Option* o : app->get_options()) {
      if (o->get_group().empty()) continue;  // hidden
      (o->get_positional() ? positionals : options).push_back(o);
    }
    // The help flag last, as "show this help" rows usually are.
    const CLI::Option* help = app->get_help_ptr();
    std::stable_partition(options.begin(), options.end(), [help](const CLI::Option* o) { return o != help; });
    const auto commands = app->get_subcommands([](const CLI::App* sub) { return !sub->get_name().empty(); });

    std::ostringstream s;
    s << "usage: " << name;
    if (!options.empty()) s << " [options]";
    for (const CLI::Option* p : positionals)
      s << (p->get_required() ? " " : " [") << p->get_name(true) << (p->get_required() ? "" : "]");
    if (!commands.empty()) s << (app->get_require_subcommand_min() > 0 ? " COMMAND ..." : " [COMMAND ...]");
    s << "\n\n";
    if (!app->get_description().empty()) s << app->get_description() << "\n\n";
    for (const CLI::Option* p : positionals) s << detail::help_row(p->get_name(true), p->get_description());
    for (const CLI::Option* o : options) {
      std::string label = o->get_name(false, true);
      for (size_t at = label.find(','); at != std::string::npos; at = label.find(',', at + 2)) label.replace(at, 1, ", ");
      if (o->get_type_size_max() > 0 && o->get_items_expected_max() > 0 && !o->get_type_name().empty())
        label += " " + o->get_type_name();
      s << detail::help_row(label, o->get_description());
    }
    if (!commands.empty()) {
      s << "\ncommands (" << name << " COMMAND --help for each):\n";
      for (const CLI::App* c : commands) s << detail::help_row(c->get_name(), c->get_description());
    }
    if (!app->get_footer().empty()) s << "\n" << app->get_footer() << "\n";
    return s.str();
  }
};

// SensorCL's style for `app` and its subcommands (subcommands added later
// inherit it): the help layout above, -h/--help described alike, and an
// option given twice takes its last value. Call it before adding options.
inline void apply_style(CLI::App& app) {
  app.formatter(std::make_shared<HelpFormatter>());
  if (app.get_help_ptr()) app.set_help_flag("-h,--help", "show this help and exit");
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) apply_style(*sub);
}

// A number option into *out: anything but a finite number that
// std::from_chars takes whole and that lies within `range` is a usage error
// "<name>: expects a number from <min> to <max>, got '<value>'".
//
// Each value is parsed once, by the option's validator, which also stores
// it: CLI11 runs validators on every value given, in order, before it keeps
// the last (apply_style's TakeLast), so "--seed 1 --seed -1" and
// "--seed -1 --seed 1" are both errors and *out ends at the last value.
template <class T>
  requires std::is_arithmetic_v<T>
CLI::Option* add_number(CLI::App& app, const std::string& name, const std::string& metavar, const std::string& help,
                        T* out, Range<T> range) {
  const std::string expects = "expects a number from " + detail::text(range.min) + " to " + detail::text(range.max);
  CLI::Validator number(
      [out, range, expects](std::string& v) {
        T value{};
        if (!detail::parse_number(v, value) || value < range.min || value > range.max)
          return expects + ", got '" + v + "'";
        *out = value;
        return std::string();
      },
      "");
  CLI::Option* opt = app.add_option(name, help);
  opt->type_name(metavar);
  opt->check(number);
  return opt;
}

// Parses the command line into `app`. Returns -1 when the program is to go
// on; otherwise what it should exit with, having written it: 0 after --help
// (the usage of the subcommand asked about, on `out`), 2 after a usage error
// (one line "<program>: <reason>" on `err`, <program> the top app's name).
inline int parse_status(CLI::App& app, int argc, const char* const* argv, std::ostream& out = std::cout,
                        std::ostream& err = std::cerr) {
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) {
      app.exit(e, out, err);  // the help (CallForHelp, CallForAllHelp)
      out.flush();
      return 0;
    }
    std::string reason = e.what();
    // CLI11 checks required positionals and subcommands before it complains
    // about arguments it did not expect: "raycast --bogus" would say "MESH is
    // required". The unexpected argument is the likelier mistake.
    if (dynamic_cast<const CLI::RequiredError*>(&e) && !app.get_allow_extras() && !app.remaining(true).empty())
      reason = CLI::ExtrasError(app.remaining(true)).what();
    for (char& c : reason)
      if (c == '\n' || c == '\r') c = ' ';
    // CLI11's own wording ("The following argument was not expected: x",
    // "MESH is required", "--out: 1 required DIR missing") points to --help;
    // a value that fails its check says what is expected instead.
    if (!dynamic_cast<const CLI::ValidationError*>(&e)) reason += " (see --help)";
    err << app.get_name() << ": " << reason << std::endl;
    return 2;
  }
}

// parse_status(), exiting the process with its status unless the program is
// to go on; returns 0 then.
inline int parse_or_exit(CLI::App& app, int argc, const char* const* argv) {
  const int status = parse_status(app, argc, argv);
  if (status >= 0) std::exit(status);
  return 0;
}

// The tools' command line: options bound to variables, then parse(), then
// require() for checks that need the library, then run(the work).
class CommandLine {
public:
  CommandLine(std::string program, std::string summary) : app_(std::move(summary), std::move(program)) {
    apply_style(app_);
  }

  void flag(const std::string& name, const std::string& help, bool* out) { app_.add_flag(name, *out, help); }
  void option(const std::string& name, const std::string& metavar, const std::string& help, std::string* out) {
    app_.add_option(name, *out, help)->type_name(metavar);
  }
  // A number within `range`; anything else (not a number, NaN, infinite,
  // out of range, a sign on an unsigned option) is a usage error.
  template <class T>
    requires std::is_arithmetic_v<T>
  void option(const std::string& name, const std::string& metavar, const std::string& help, T* out,
              Range<T> range) {
    add_number(app_, name, metavar, help, out, range);
  }
  // Positional arguments, in order; `required` of them must be given.
  void positional(const std::string& metavar, const std::string& help, std::string* out, bool required = true) {
    app_.add_option(metavar, *out, help)->required(required);
  }

  // --help: prints usage() and exits 0; a usage error: one line, exit 2.
  void parse(int argc, char** argv) { parse_or_exit(app_, argc, argv); }

  // Whether the option appeared on the command line (after parse()).
  bool given(const std::string& name) const { return app_.count(name) > 0; }

  // A usage error found after parse(): usage_error() under the program's name.
  [[noreturn]] void fail(const std::string& reason) const { usage_error(app_.get_name(), reason); }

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
      std::cerr << app_.get_name() << ": " << e.what() << "\n";
      return 1;
    }
  }

  std::string usage() const { return app_.help(); }

  // The CLI::App underneath, for what this interface does not cover.
  CLI::App& app() { return app_; }
  const CLI::App& app() const { return app_; }

private:
  CLI::App app_;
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
