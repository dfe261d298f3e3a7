#pragma once
// The scheduling policy: which ray-traced sensor renders on which device.
//
// 1. Sensors with the same update rate and start offset form a group: their
//    frames start at the same moments, so they share scene updates.
// 2. A group's cost is the rays it casts per simulated second (rays per
//    frame x rate); the fair share is the total cost over the device count.
// 3. Groups, largest first, go whole to the least loaded device (ties: lowest
//    index) when that keeps it within the fair share, or when the group has a
//    single sensor. Otherwise the group is dealt sensor by sensor, largest
//    first, to whichever device is least loaded at that moment, and becomes
//    one part per device it landed on. Devices stay balanced to within one
//    sensor's cost, and only groups that cannot fit are split.
// More groups than devices: devices take several groups. More devices than
// groups: large groups are split, and single sensors leave devices idle.
// The plan depends only on the sensors, never on timing: runs are repeatable.
#include <cstdint>
#include <string>
#include <vector>

#include "sensorcl/engine/frame.hpp"

namespace sensorcl {

struct SensorLoad {
  SensorId id = 0;
  double rate = 0;
  double offset = 0;
  double rays_per_frame = 0;
  double cost() const { return rays_per_frame * rate; }
};

struct PlanGroup {
  double rate = 0, offset = 0;
  std::vector<SensorId> sensors;
  size_t device = 0;
  double cost = 0;     // rays per simulated second
  bool split = false;  // one part of a larger group
};

struct Plan {
  size_t device_count = 0;
  std::vector<PlanGroup> groups;
  std::vector<double> device_cost;               // rays per simulated second
  std::vector<double> device_updates_per_second; // distinct frame-start moments per simulated second
  size_t device_of(SensorId id) const;           // throws for an unknown sensor
  std::string describe() const;
};

Plan make_plan(const std::vector<SensorLoad>& sensors, size_t device_count);

}  // namespace sensorcl
