#include "bench/child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "sensorcl/engine/base/error.hpp"

extern char** environ;

namespace sensorcl::bench {
namespace {

constexpr const char* kChildEnv = "SENSORCL_BENCH_CHILD";
constexpr const char* kResultTag = "sensorcl-bench-child-result";

double seconds(const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); }

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\') out += "\\\\";
    else if (c == '\n') out += "\\n";
    else if (c == '\t') out += "\\t";
    else out += c;
  }
  return out;
}

std::string unescape(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] != '\\' || i + 1 == s.size()) {
      out += s[i];
      continue;
    }
    const char c = s[++i];
    out += c == 'n' ? '\n' : c == 't' ? '\t' : c;
  }
  return out;
}

Fields split_fields(const std::string& text, char sep, bool unescaped) {
  Fields f;
  std::istringstream in(text);
  for (std::string item; std::getline(in, item, sep);) {
    const auto eq = item.find('=');
    if (eq != std::string::npos) f[item.substr(0, eq)] = unescaped ? unescape(item.substr(eq + 1)) : item.substr(eq + 1);
  }
  return f;
}

}  // namespace

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one;
  in >> one;
  return one.empty() ? "?" : one;
}

double machine_busy_seconds() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  double user = 0, nice = 0, system = 0, idle = 0, iowait = 0, irq = 0, softirq = 0, steal = 0;
  in >> cpu >> user >> nice >> system >> idle >> iowait >> irq >> softirq >> steal;
  const double hz = static_cast<double>(sysconf(_SC_CLK_TCK));
  return in && hz > 0 ? (user + nice + system + irq + softirq + steal) / hz : 0.0;
}

double own_cpu_seconds() {
  rusage self{}, children{};
  getrusage(RUSAGE_SELF, &self);
  getrusage(RUSAGE_CHILDREN, &children);
  return seconds(self.ru_utime) + seconds(self.ru_stime) + seconds(children.ru_utime) + seconds(children.ru_stime);
}

double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return seconds(u.ru_utime) + seconds(u.ru_stime);
}

size_t process_threads() {
  size_t n = 0;
  std::error_code ec;
  for (std::filesystem::directory_iterator it("/proc/self/task", ec), end; !ec && it != end; it.increment(ec)) ++n;
  return n;
}

unsigned hardware_threads() { return std::max(1u, std::thread::hardware_concurrency()); }

double field_number(const Fields& f, const std::string& key, const std::string& where) {
  const auto it = f.find(key);
  if (it == f.end()) throw Error("missing field '" + key + "'", where);
  try {
    size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size()) throw std::invalid_argument("trailing text");
    return v;
  } catch (const std::exception&) {
    throw Error("bad value '" + it->second + "' for '" + key + "'", where);
  }
}

const std::string& field_text(const Fields& f, const std::string& key, const std::string& where) {
  const auto it = f.find(key);
  if (it == f.end()) throw Error("missing field '" + key + "'", where);
  return it->second;
}

std::string encode_spec(const Fields& spec) {
  std::string s;
  for (const auto& [k, v] : spec) {
    if (v.find(';') != std::string::npos || k.find_first_of(";=") != std::string::npos)
      throw Error("spec field '" + k + "' holds ';' or '='", "bench child spec");
    s += (s.empty() ? "" : ";") + k + "=" + v;
  }
  return s;
}

Fields decode_spec(const std::string& text) { return split_fields(text, ';', false); }

const char* child_spec(const std::string& study) {
  const char* v = std::getenv(kChildEnv);
  if (!v) return nullptr;
  const std::string prefix = study + ":";
  if (std::strncmp(v, prefix.c_str(), prefix.size()) != 0)
    throw Error(std::string(kChildEnv) + "='" + v + "' is not a spec for study " + study, "bench child");
  return v + prefix.size();
}

void print_child_result(const Fields& result) {
  std::cout << kResultTag;
  for (const auto& [k, v] : result) std::cout << '\t' << k << '=' << escape(v);
  std::cout << std::endl;
}

Fields run_child(const ChildRun& run, const StudyOptions& opt) {
  const std::string where = run.study + ": child run " + run.label;
  std::vector<std::string> args = {"sensorcl-bench", run.study, "--out", opt.out.string(),
                                   "--seed", std::to_string(opt.seed), "--device-kind", opt.device_kind};
  // The inherited environment without PoCL's device configuration and
  // without a stale child spec.
  const std::string dropped[] = {"POCL_DEVICES", "POCL_MAX_PTHREAD_COUNT", "POCL_CPU_MAX_CU_NUM", kChildEnv};
  std::vector<std::string> env;
  for (char** e = environ; e && *e; ++e) {
    const std::string kv = *e;
    const std::string key = kv.substr(0, kv.find('='));
    if (std::find(std::begin(dropped), std::end(dropped), key) == std::end(dropped)) env.push_back(kv);
  }
  for (const auto& [k, v] : run.env) env.push_back(k + "=" + v);
  env.push_back(std::string(kChildEnv) + "=" + run.study + ":" + encode_spec(run.spec));
  std::vector<char*> argv, envp;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  for (auto& e : env) envp.push_back(e.data());
  envp.push_back(nullptr);

  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw Error(std::string("pipe: ") + std::strerror(errno), where);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);  // dup2 clears close-on-exec
  pid_t pid = 0;
  // /proc/self/exe rather than its target: the children run this very image
  // even when the build replaces the file meanwhile.
  const int rc = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    throw Error(std::string("posix_spawn /proc/self/exe: ") + std::strerror(rc), where);
  }
  // Read until the child closes its stdout; a child that hangs is killed.
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration<double>(run.timeout_seconds);
  std::string out;
  char buf[4096];
  bool timed_out = false;
  for (;;) {
    pollfd p{fds[0], POLLIN, 0};
    const int ready = poll(&p, 1, 1000);
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) {
      if (Clock::now() > deadline) {
        timed_out = true;
        kill(pid, SIGKILL);
        break;
      }
      continue;
    }
    const ssize_t n = read(fds[0], buf, sizeof(buf));
    if (n > 0) out.append(buf, static_cast<size_t>(n));
    else if (n == 0 || errno != EINTR) break;
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) throw Error("no result after " + std::to_string(int(run.timeout_seconds)) + " s; killed", where);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(WIFEXITED(status) ? "exited with status " + std::to_string(WEXITSTATUS(status))
                                  : "killed by signal " + std::to_string(WTERMSIG(status)),
                where);
  std::istringstream lines(out);
  for (std::string line; std::getline(lines, line);)
    if (line.rfind(kResultTag, 0) == 0) return split_fields(line.substr(std::strlen(kResultTag)), '\t', true);
  throw Error("no result line in the child's output", where);
}

}  // namespace sensorcl::bench
