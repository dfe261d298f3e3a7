#pragma once
// The scheduling policy: which ray-traced sensor renders on which device.
//
// 1. Sensors with the same update rate and start offset form a group: their
//    frames start at the same moments, so they share scene updates.
// 2. A group's cost is the rays it casts per simulated second (rays per
//    frame x rate). The fair share is the total cost over the device count.
// 3. A group costing more than the fair share (and with more than one
//    sensor) is split into min(sensors, devices, ceil(cost / fair)) parts,
//    its sensors dealt largest first to the cheapest part.
// 4. Groups and parts, largest first, go to the least loaded device (ties:
//    lowest index) - longest-processing-time scheduling, within 4/3 of the
//    best balance.
// More groups than devices: devices take several groups. More devices than
// groups: groups are split where that helps, otherwise devices stay idle.
// The result depends only on the sensors, never on timing: runs are repeatable.
#include <cstdint>
#include <string>
#include <vector>

#include "engine/frame.hpp"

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
  std::vector<double> device_updates_per_second; // scene updates per simulated second
  size_t device_of(SensorId id) const;           // throws for an unknown sensor
  std::string describe() const;
};

Plan make_plan(const std::vector<SensorLoad>& sensors, size_t device_count);

}  // namespace sensorcl
