// The logger of engine/log.hpp: one level (an atomic, so testing it costs a
// load), one sink behind one mutex, the environment read once.
#include "sensorcl/engine/base/log.hpp"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <mutex>

namespace sensorcl {
namespace {

constexpr LogLevel kDefaultLevel = LogLevel::Warning;
constexpr int kUnread = -1;  // SENSORCL_LOG not read yet

// Constant-initialised, so logging from another file's static initialiser
// finds them ready.
std::atomic<int> g_level{kUnread};
std::once_flag g_environment_read;
std::mutex g_sink_mutex;
// True on a thread while it runs the user's sink: a message the sink logs
// itself goes to stderr instead of deadlocking on g_sink_mutex.
thread_local bool t_in_sink = false;

LogSink& user_sink() {
  static LogSink sink;
  return sink;
}

// "sensorcl: <level>: " before every line, so each line of a build log can be
// told from the program's own output; one write, so lines stay whole.
void write_stderr(LogLevel level, std::string_view message) {
  if (!message.empty() && message.back() == '\n') message.remove_suffix(1);
  const std::string prefix = std::string("sensorcl: ") + log_level_name(level) + ": ";
  std::string text;
  size_t start = 0;
  while (true) {
    const size_t end = message.find('\n', start);
    text += prefix;
    text += message.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    text += '\n';
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  std::fwrite(text.data(), 1, text.size(), stderr);
  std::fflush(stderr);
}

struct InSink {
  InSink() { t_in_sink = true; }
  ~InSink() { t_in_sink = false; }
  InSink(const InSink&) = delete;
  InSink& operator=(const InSink&) = delete;
};

// To the user's sink or stderr, whatever the level.
void deliver(LogLevel level, std::string_view message) {
  if (t_in_sink) return write_stderr(level, message);
  std::lock_guard lock(g_sink_mutex);
  const LogSink& sink = user_sink();
  if (!sink) return write_stderr(level, message);
  InSink guard;
  sink(level, message);
}

struct EnvironmentLevel {
  LogLevel level = kDefaultLevel;
  std::string complaint;  // non-empty: the value was not a level
};

EnvironmentLevel level_from_environment() {
  const char* value = std::getenv("SENSORCL_LOG");
  if (!value || !*value) return {};
  if (const auto level = parse_log_level(value)) return {*level, ""};
  return {kDefaultLevel, std::string("SENSORCL_LOG='") + value +
                             "' is not a log level (error, warning, info or debug); the level stays 'warning'"};
}

int current_level() {
  const int level = g_level.load(std::memory_order_relaxed);
  if (level != kUnread) return level;
  std::call_once(g_environment_read, [] {
    const EnvironmentLevel env = level_from_environment();
    int unread = kUnread;  // a set_log_level() meanwhile wins over the environment
    g_level.compare_exchange_strong(unread, static_cast<int>(env.level));
    if (!env.complaint.empty()) deliver(LogLevel::Warning, env.complaint);
  });
  return g_level.load(std::memory_order_relaxed);
}

}  // namespace

const char* log_level_name(LogLevel level) {
  switch (level) {
    case LogLevel::Error: return "error";
    case LogLevel::Warning: return "warning";
    case LogLevel::Info: return "info";
    case LogLevel::Debug: return "debug";
  }
  return "unknown";
}

std::optional<LogLevel> parse_log_level(std::string_view text) {
  for (LogLevel level : {LogLevel::Error, LogLevel::Warning, LogLevel::Info, LogLevel::Debug})
    if (text == log_level_name(level)) return level;
  return std::nullopt;
}

void set_log_level(LogLevel level) { g_level.store(static_cast<int>(level), std::memory_order_relaxed); }

LogLevel log_level() { return static_cast<LogLevel>(current_level()); }

bool log_enabled(LogLevel level) { return static_cast<int>(level) <= current_level(); }

void set_log_sink(LogSink sink) {
  std::lock_guard lock(g_sink_mutex);  // waits for a message being delivered
  user_sink() = std::move(sink);
}

void configure_log_from_environment() {
  const EnvironmentLevel env = level_from_environment();
  set_log_level(env.level);
  if (!env.complaint.empty()) log_message(LogLevel::Warning, env.complaint);
}

void log_message(LogLevel level, std::string_view message) {
  if (log_enabled(level)) deliver(level, message);
}

}  // namespace sensorcl
