#pragma once
// What a study can read about its own process: CPU seconds of all threads
// (PoCL's workers included: other processes' load moves them much less than
// wall time), the peak resident set and its reset (Linux /proc).
#include <sys/resource.h>

#include <fstream>
#include <string>

#ifdef __GLIBC__
#include <malloc.h>
#endif

namespace sensorcl::bench {

// User + system CPU seconds of the whole process (every thread).
inline double process_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Hands memory freed so far back to the system and resets the peak resident
// set to the current one (Linux: "5" to clear_refs), so the next peak read
// is the next configuration's own. False where the kernel refuses.
inline bool reset_peak_rss() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
  f.flush();
  return bool(f);
}

// Peak resident set in MiB (VmHWM), 0 where /proc is missing.
inline double peak_rss_mib() {
  std::ifstream f("/proc/self/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return 0.0;
}

}  // namespace sensorcl::bench
