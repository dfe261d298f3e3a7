#pragma once
// Shared test fixtures: one device set per test process (kernels build once),
// and small geometry helpers.
#include <random>

#include "engine/device_set.hpp"

namespace sensorcl::test {

inline DeviceSet& devices() {
  static DeviceSet set = DeviceSet::open();
  return set;
}
inline Device& device() { return devices()[0]; }

}  // namespace sensorcl::test
