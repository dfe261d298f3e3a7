#pragma once
// Progress of a long run: what SensorManager::update() hands to
// ManagerOptions::progress, and the clock that decides when.
//
//   ManagerOptions options;
//   options.progress = [](const Progress& p) {
//     std::fprintf(stderr, "\r%.2f s simulated, %llu frames, %.1f s", p.simulated_time,
//                  (unsigned long long)p.frames_delivered, p.wall_seconds);
//   };
//
// The callback runs on the thread that calls update() or flush(): at the
// first update(), then at the first update() at least
// ManagerOptions::progress_interval wall seconds after the previous call
// (0: at every update), and at every flush() (final = true), so the last
// call a run sees has its final counts. Reports are about the wall clock, so
// when they come differs from run to run; what the sensors output does not.
// An exception from the callback leaves update() or flush() after the frames
// of that call were delivered.
#include <chrono>
#include <cstdint>
#include <functional>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

struct SENSORCL_API Progress {
  double simulated_start = 0;     // s, the world's time at the first update()
  double simulated_time = 0;      // s, the world's time now
  double wall_seconds = 0;        // since the first update()
  uint64_t updates = 0;           // update() calls so far
  uint64_t frames_delivered = 0;  // frames delivered to the sensors' outputs, all sensors together
  uint64_t frames_in_flight = 0;  // submitted and not delivered yet
  bool final = false;             // from flush()

  // Simulated seconds per wall second so far; 0 before any wall time passed.
  double real_time_factor() const {
    return wall_seconds > 0 ? (simulated_time - simulated_start) / wall_seconds : 0.0;
  }
};

using ProgressCallback = std::function<void(const Progress&)>;

// Counts updates and says when a report is due (see the top of the file).
class SENSORCL_API ProgressClock {
public:
  using Clock = std::chrono::steady_clock;

  // At each update(); the first one starts the wall clock.
  void count_update(double simulated_time) {
    if (updates_++ == 0) {
      start_ = Clock::now();
      simulated_start_ = simulated_time;
    }
  }
  // True at the first call, then once `interval` seconds have passed since
  // the last true; `force` (a flush) is always due.
  bool due(double interval, bool force) {
    const Clock::time_point now = Clock::now();
    if (!force && reported_ && std::chrono::duration<double>(now - last_).count() < interval) return false;
    reported_ = true;
    last_ = now;
    return true;
  }
  // The time fields of a report; the manager adds the frame counts.
  Progress snapshot(double simulated_time) const {
    Progress p;
    p.simulated_start = simulated_start_;
    p.simulated_time = simulated_time;
    p.wall_seconds = updates_ ? std::chrono::duration<double>(Clock::now() - start_).count() : 0.0;
    p.updates = updates_;
    return p;
  }

private:
  uint64_t updates_ = 0;
  double simulated_start_ = 0;
  Clock::time_point start_{}, last_{};
  bool reported_ = false;
};

}  // namespace sensorcl
