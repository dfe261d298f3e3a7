#pragma once
// SensorCL's logger: what the library tells a user while it works (devices
// opened, programs built, meshes loaded, the manager's plan) and warnings
// where it does something surprising instead of failing (a clamped input, a
// material library that is not there).
//
//   log_info("opened ", device.label(), ", packet width ", width);
//
// Levels, most severe first: error, warning, info, debug. By default only
// warnings and errors are written, to stderr, one line each:
//   sensorcl: warning: steering 0.9 rad of vehicle 0 clamped to 0.6 rad
// (a message of several lines, such as a build log, gets the prefix on every
// line). SENSORCL_LOG=error|warning|info|debug in the environment sets the
// level, read once at the logger's first use; any other value leaves the
// default and is reported by one warning naming the accepted values.
// set_log_level() overrides both; set_log_sink() sends every message at or
// above the level to a function of the user's instead (nullptr: back to
// stderr).
//
// Thread-safe: device workers log from their own threads. Messages reach the
// sink one at a time (the sink needs no lock of its own), and once
// set_log_sink() returns, the old sink is never called again. A sink must not
// itself log: such a message goes straight to stderr.
//
// Cheap when disabled: log_info(...) and friends test the level before they
// format anything. Their arguments are still evaluated, so guard an
// expensive one (plan().describe()) with `if (log_enabled(LogLevel::Info))`.
//
// Only the standard library: scene/ and engine/ may both use this.
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

enum class LogLevel { Error = 0, Warning = 1, Info = 2, Debug = 3 };

using LogSink = std::function<void(LogLevel level, std::string_view message)>;

// "error", "warning", "info", "debug".
SENSORCL_API const char* log_level_name(LogLevel level);
// The level `text` names (exactly one of log_level_name's words), or nothing.
SENSORCL_API std::optional<LogLevel> parse_log_level(std::string_view text);

// Messages at `level` and more severe are written; the rest are dropped.
SENSORCL_API void set_log_level(LogLevel level);
SENSORCL_API LogLevel log_level();
SENSORCL_API bool log_enabled(LogLevel level);

// Where messages go; nullptr restores the default (stderr).
SENSORCL_API void set_log_sink(LogSink sink);

// Reads SENSORCL_LOG again (the logger reads it once by itself, at its first
// use): a valid value sets the level, an empty or absent one restores the
// default (warning), anything else keeps the default and logs one warning
// through the current sink. For a program that changes its environment.
SENSORCL_API void configure_log_from_environment();

// One message, if `level` is enabled. No trailing newline needed.
SENSORCL_API void log_message(LogLevel level, std::string_view message);

namespace detail {
template <class... Parts>
void log_parts(LogLevel level, const Parts&... parts) {
  if (!log_enabled(level)) return;
  std::ostringstream text;
  (text << ... << parts);
  log_message(level, text.str());
}
}  // namespace detail

// The parts are streamed (operator<<) into one message, only when enabled.
template <class... Parts>
void log_error(const Parts&... parts) {
  detail::log_parts(LogLevel::Error, parts...);
}
template <class... Parts>
void log_warning(const Parts&... parts) {
  detail::log_parts(LogLevel::Warning, parts...);
}
template <class... Parts>
void log_info(const Parts&... parts) {
  detail::log_parts(LogLevel::Info, parts...);
}
template <class... Parts>
void log_debug(const Parts&... parts) {
  detail::log_parts(LogLevel::Debug, parts...);
}

}  // namespace sensorcl
