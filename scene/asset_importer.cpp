// import_asset's Assimp formats run in a child process, sensorcl-import
// (scene/importer/main.cpp), so that a crash, a runaway allocation or a hang in Assimp's
// parsers becomes a sensorcl::Error here (scene/asset_wire.hpp says why).
//
// The child writes the FileAsset's bytes to stdout and, on stderr, one line per log message
// ("W text", "I text") and at most one error ("E where<TAB>reason"); anything else on
// stderr (a sanitizer's or Assimp's own output) is quoted in the error of a failed import.
// Found, in order, at $SENSORCL_IMPORTER, beside the library or executable that holds this
// code (and in its ../libexec), in the build tree, and at the install prefix's libexec.
#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/asset_wire.hpp"

extern char** environ;

namespace sensorcl::asset_io {

namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxOutputBytes = size_t(1) << 32;   // 4 GiB

bool executable(const fs::path& p) { return !p.empty() && ::access(p.c_str(), X_OK) == 0 && fs::is_regular_file(p); }

fs::path importer_path(const std::string& where) {
  if (const char* env = std::getenv("SENSORCL_IMPORTER"); env && *env) {
    if (!executable(env)) throw Error(std::string("SENSORCL_IMPORTER is not an executable file: ") + env, where);
    return env;
  }
  std::vector<fs::path> dirs;
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&importer_path), &info) && info.dli_fname && *info.dli_fname)
    dirs.push_back(fs::absolute(info.dli_fname).parent_path());
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) dirs.push_back(self.parent_path());
  std::vector<fs::path> candidates;
  for (const fs::path& d : dirs) {
    candidates.push_back(d / "sensorcl-import");
    candidates.push_back(d / ".." / "libexec" / "sensorcl-import");
  }
  candidates.push_back(SENSORCL_IMPORTER_BUILD_PATH);
  candidates.push_back(SENSORCL_IMPORTER_INSTALL_PATH);
  std::string looked;
  for (const fs::path& c : candidates) {
    if (executable(c)) return c;
    looked += (looked.empty() ? "" : ", ") + c.lexically_normal().string();
  }
  throw Error("the model importer sensorcl-import is not installed (looked at " + looked +
                  "; SENSORCL_IMPORTER may name it)",
              where);
}

struct Child {
  std::string out, err;
  int status = 0;
  bool timed_out = false, reaped = false;
};

// The child's pid and pipe ends, which are killed, closed and reaped however the reading
// ends (an exception included: a child left behind would block on a full pipe forever).
class ChildGuard {
public:
  ChildGuard(pid_t pid, int out_fd, int err_fd) : pid_(pid), fds_{{out_fd, POLLIN, 0}, {err_fd, POLLIN, 0}} {}
  ChildGuard(const ChildGuard&) = delete;
  ChildGuard& operator=(const ChildGuard&) = delete;
  ~ChildGuard() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      reap(status);
    }
    close_all();
  }
  pollfd* fds() { return fds_; }
  int open() const { return (fds_[0].fd >= 0) + (fds_[1].fd >= 0); }
  void close(int i) {
    ::close(fds_[i].fd);
    fds_[i].fd = -1;
  }
  void close_all() {
    for (int i = 0; i < 2; ++i)
      if (fds_[i].fd >= 0) close(i);
  }
  // Kills the child first if it still has pipes open; false if it could not be reaped
  // (SIGCHLD ignored by the host process, for one).
  bool finish(int& status) {
    if (open() > 0) ::kill(pid_, SIGKILL);
    close_all();
    const bool ok = reap(status);
    pid_ = -1;
    return ok;
  }

private:
  bool reap(int& status) {
    pid_t r;
    while ((r = ::waitpid(pid_, &status, 0)) < 0 && errno == EINTR) {
    }
    return r == pid_;
  }
  pid_t pid_;
  pollfd fds_[2];
};

// Reads both pipes to their ends (or the deadline), then reaps the child.
Child collect(pid_t pid, int out_fd, int err_fd, double timeout_s, const std::string& where) {
  ChildGuard child(pid, out_fd, err_fd);
  Child c;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(std::min(timeout_s, 1e7)));  // no overflow
  std::string* sinks[2] = {&c.out, &c.err};
  char buffer[1 << 16];
  bool too_big = false;
  while (child.open() > 0 && !too_big) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      c.timed_out = true;
      break;
    }
    const int n = ::poll(child.fds(), 2, int(std::min<long long>(left.count(), 1000)));
    if (n < 0 && errno != EINTR) break;
    for (int i = 0; i < 2; ++i) {
      const pollfd& f = child.fds()[i];
      if (f.fd < 0 || !(f.revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t got = ::read(f.fd, buffer, sizeof buffer);
      if (got > 0) {
        sinks[i]->append(buffer, size_t(got));
        too_big = too_big || c.out.size() > kMaxOutputBytes || c.err.size() > (size_t(1) << 24);
      } else if (got == 0 || errno != EINTR) {
        child.close(i);
      }
    }
  }
  c.reaped = child.finish(c.status);
  if (too_big) throw Error("the importer's output exceeds its limit (a model this large is not supported)", where);
  return c;
}

Child spawn(const fs::path& importer, const fs::path& file, double timeout_s, const std::string& where) {
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0) throw Error(std::string("cannot create a pipe: ") + std::strerror(errno), where);
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(out[0]);
    ::close(out[1]);
    throw Error(std::string("cannot create a pipe: ") + std::strerror(errno), where);
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);  // dup2 clears close-on-exec
  posix_spawn_file_actions_adddup2(&actions, err[1], 2);
  const std::string program = importer.string(), path = file.string();
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>("--"),
                             const_cast<char*>(path.c_str()), nullptr};
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(out[1]);
  ::close(err[1]);
  if (rc != 0) {
    ::close(out[0]);
    ::close(err[0]);
    throw Error("cannot start the model importer " + program + ": " + std::strerror(rc), where);
  }
  return collect(pid, out[0], err[0], timeout_s, where);
}

// Relays the child's log lines; returns its error line's parts, and what else it printed.
void read_messages(const std::string& err, std::string& error_where, std::string& error_reason, std::string& other) {
  size_t pos = 0;
  while (pos < err.size()) {
    const size_t nl = std::min(err.find('\n', pos), err.size());
    const std::string line = err.substr(pos, nl - pos);
    pos = nl + 1;
    if (line.rfind("W ", 0) == 0) log_warning(line.substr(2));
    else if (line.rfind("I ", 0) == 0) log_info(line.substr(2));
    else if (line.rfind("E ", 0) == 0 && line.find('\t') != std::string::npos) {
      error_where = line.substr(2, line.find('\t') - 2);
      error_reason = line.substr(line.find('\t') + 1);
    } else if (!line.empty() && other.size() < 600) {
      other += (other.empty() ? "" : " | ") + line;
    }
  }
}

}  // namespace

FileAsset read_with_assimp(const fs::path& file, double timeout_s) {
  const std::string where = file.string();
  if (!fs::is_regular_file(file)) throw Error("file not found", where);
  const Child c = spawn(importer_path(where), file, timeout_s, where);
  std::string error_where, error_reason, other;
  read_messages(c.err, error_where, error_reason, other);
  if (c.timed_out) {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", timeout_s);
    throw Error(std::string("Assimp did not finish reading the file in ") + limit + " s (ImportOptions::timeout_s)", where);
  }
  if (!c.reaped) throw Error("the model importer's exit status is lost (is SIGCHLD ignored?)", where);
  if (WIFSIGNALED(c.status))
    throw Error(std::string("Assimp crashed reading the file (") + strsignal(WTERMSIG(c.status)) + ")" +
                    (other.empty() ? "" : ": " + other),
                where);
  if (!error_reason.empty()) throw Error(error_reason, error_where.empty() ? where : error_where);
  if (!WIFEXITED(c.status) || WEXITSTATUS(c.status) != 0)
    throw Error("the model importer failed (exit " + std::to_string(WEXITSTATUS(c.status)) + ")" +
                    (other.empty() ? "" : ": " + other),
                where);
  return decode(c.out, where);
}

}  // namespace sensorcl::asset_io
