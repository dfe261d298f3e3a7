#pragma once
// A sensor frame as users receive it: typed channels (engine/base/channel.hpp:
// a range image, an 8-bit image, a point cloud, a GPS fix), who made it,
// when, and where the sensor was.
//
// Stamps (simulated seconds; sensors/sensor.hpp has the timing rule):
//   start      the collection window opens: frame k starts at offset + k / rate
//   end        the window closes: start + window (= start for an instant)
//   available  the user may see the frame: end + lag
// A GPS fix's own time is its "time" channel (the window midpoint).
//
// Poses. pose_start and pose_end are the sensor's sensor-to-world pose (the
// mount body's pose at that moment composed with the mount pose; double, unit
// quaternion) at `start` and `end`. A sensor that fires across its window
// sees the pose at fraction f in [0, 1] of it as pose_at(f): position
// lerped, rotation normalised-lerped with pose_end's quaternion first put in
// pose_start's hemisphere - the rule of kernels/pose.h (which evaluates it in
// float). For the rolling lidar, column i of `columns` fires at
// f = i / columns (time start + (end - start) i / columns, the time offset
// of its points), and its "points" are in the sensor frame of that pose: a
// point p of column i is pose_at(i / columns) * p in the world. Camera
// exposures sample the same rule at their samples' fractions; depth cameras
// see the scene and themselves at `start` (pose_start), whatever the window.
//
// frame_id names the sensor frame for TF-style consumers: the sensor's
// frame_id() (its name unless set, engine/sensor.hpp).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>
#include <vector>

#include "sensorcl/engine/base/channel.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/base/pose.hpp"

namespace sensorcl {

using SensorId = uint32_t;

struct SENSORCL_API Frame {
  SensorId sensor = 0;      // index in its manager
  std::string sensor_name;  // the sensor's name()
  std::string frame_id;     // the sensor's frame_id() (TF frame)
  uint64_t sequence = 0;    // frame index k
  double start = 0;         // collection window [start, end], simulated seconds
  double end = 0;
  double available = 0;     // when the user may see it: end + lag
  Pose pose_start, pose_end;  // sensor-to-world at start and at end
  std::vector<Channel> channels;

  const Channel* find(std::string_view name) const;
  Channel* find(std::string_view name);
  // As find(), but a missing channel throws sensorcl::Error naming it and the sensor.
  const Channel& channel(std::string_view name) const;
  Channel& channel(std::string_view name);
  // The sensor's pose at fraction f of the window (rule above; f clamped to [0, 1]).
  Pose pose_at(double f) const;
};

}  // namespace sensorcl
