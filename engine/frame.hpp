#pragma once
// A sensor frame as users receive it: named float channels (a range image, a
// point cloud, a GPS fix) with the frame's sequence number and the interval
// over which it was collected.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

using SensorId = uint32_t;

struct SENSORCL_API Channel {
  std::string name;
  uint32_t width = 0;       // elements per row (image width, points)
  uint32_t height = 1;      // rows (image height; 1 for lists)
  uint32_t components = 1;  // floats per element
  std::vector<float> values;  // row-major, width * height * components

  float at(uint32_t x, uint32_t y, uint32_t c = 0) const {
    return values[(size_t(y) * width + x) * components + c];
  }
};

struct SENSORCL_API Frame {
  SensorId sensor = 0;
  uint64_t sequence = 0;  // frame index k
  double start = 0;       // collection interval [start, end], simulated seconds
  double end = 0;
  double available = 0;   // when the user may see it: end + lag
  std::vector<Channel> channels;

  const Channel* find(std::string_view name) const {
    for (const auto& c : channels)
      if (c.name == name) return &c;
    return nullptr;
  }
};

}  // namespace sensorcl
