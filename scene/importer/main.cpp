// sensorcl-import: reads one model file through Assimp and writes it to stdout in
// SensorCL's internal form (scene/asset_wire.hpp). import_asset runs it as a child process
// for every Assimp format (scene/asset_importer.cpp), so that Assimp's crashes on malformed
// files stay out of the simulation; it is not meant to be run by hand.
//
// stderr carries one line per message: "W text" (warning), "I text" (info) and, when the
// file cannot be read, "E where<TAB>reason" (exit 1).
#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <string>

#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/log.hpp"
#include "sensorcl/scene/asset_wire.hpp"

// Assimp leaks on some malformed files (scripts/asan.supp); in a sanitizer build that
// would turn this process's exit status into a failure of a read that succeeded.
// Huge allocations (a malformed count) fail as bad_alloc, which Assimp reports as an error.
extern "C" const char* __asan_default_options() {
  return "detect_leaks=0:allocator_may_return_null=1:max_allocation_size_mb=4096";
}

namespace {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  return s;
}

// Outside sanitizer builds (whose shadow memory needs the address space), the address
// space is capped at half the machine's memory: a malformed count that makes Assimp
// allocate without bound fails here as bad_alloc instead of starving the simulation.
void limit_memory() {
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
  return;
#endif
#endif
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return;
  const rlim_t half = rlim_t(pages) * rlim_t(page) / 2;
  rlimit limit{};
  if (::getrlimit(RLIMIT_AS, &limit) == 0 && (limit.rlim_cur == RLIM_INFINITY || limit.rlim_cur > half)) {
    limit.rlim_cur = half;
    ::setrlimit(RLIMIT_AS, &limit);
  }
#endif
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sensorcl;
  limit_memory();
  std::string file;
  cli::CommandLine cl("sensorcl-import",
                      "Reads a model file through Assimp and writes it to stdout in SensorCL's internal form "
                      "(run by import_asset, not by hand).");
  cl.positional("FILE", "the model file", &file);
  cl.parse(argc, argv);
  set_log_level(LogLevel::Info);
  set_log_sink([](LogLevel level, std::string_view text) {
    std::fprintf(stderr, "%c %s\n", level == LogLevel::Info ? 'I' : 'W', one_line(std::string(text)).c_str());
  });
  try {
    const std::string bytes = asset_io::encode(asset_io::read_in_process(file));
    if (std::fwrite(bytes.data(), 1, bytes.size(), stdout) != bytes.size() || std::fflush(stdout) != 0) return 3;
    return 0;
  } catch (const Error& e) {
    std::fprintf(stderr, "E %s\t%s\n", one_line(e.where()).c_str(), one_line(e.reason()).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "E %s\t%s\n", one_line(file).c_str(), one_line(e.what()).c_str());
  }
  return 1;
}
