#pragma once
// Tiny command-line parser shared by the samples, tools and the benchmark
// runner, so they all behave alike: --help prints usage and exits 0; a usage
// error prints one line "<program>: <reason>" to stderr and exits 2.
#include <cstdint>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace sensorcl::cli {

class CommandLine {
public:
  CommandLine(std::string program, std::string summary)
      : program_(std::move(program)), summary_(std::move(summary)) {}

  void flag(const std::string& name, const std::string& help, bool* out) {
    options_.push_back({name, "", help, [out](const std::string&) { *out = true; }, false});
  }
  template <class T>
  void option(const std::string& name, const std::string& metavar, const std::string& help, T* out) {
    options_.push_back({name, metavar, help, [this, name, out](const std::string& v) { convert(name, v, out); }, true});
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

  void convert(const std::string& name, const std::string& v, std::string* out) const { (void)name; *out = v; }
  template <class T>
  void convert(const std::string& name, const std::string& v, T* out) const {
    std::istringstream in(v);
    T value{};
    in >> value;
    if (in.fail() || !in.eof()) fail("option " + name + " expects a number, got '" + v + "'");
    *out = value;
  }

  std::string program_, summary_;
  std::vector<Option> options_;
  std::vector<Positional> positionals_;
  std::vector<std::string> given_;
};

}  // namespace sensorcl::cli
