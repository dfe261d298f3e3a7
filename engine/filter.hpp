#pragma once
// Filters: the stages of a sensor's chain after its generating kernel.
//
//   generate (kernel) -> DeviceFilter ... -> download -> HostFilter ... -> output
//
// Device filters enqueue kernels on the sensor's device queue, working on the
// frame's device buffers with no host round trip between them. Host filters
// (file writers, JPEG, taps) run on the downloaded frame. A custom filter is
// one class deriving from DeviceFilter or HostFilter, added with
// Sensor::add_filter(); nothing else needs registering.
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/access_point.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/frame.hpp"

namespace sensorcl {

// A channel while it lives on the device: always floats. `type` and `unit`
// are what the downloaded Channel declares (engine/frame.hpp): the download
// converts each float by device_to_host_value().
struct DeviceChannel {
  std::string name;
  uint32_t width = 0, height = 1, components = 1;
  cl::Buffer buffer;  // width * height * components floats
  ElementType type = ElementType::Float32;
  std::string unit = "";  // a default, so that older aggregate initialisers stay warning-free
  size_t size() const { return size_t(width) * height * components; }
};

struct DeviceFrame {
  std::vector<DeviceChannel> channels;
  DeviceChannel* find(const std::string& name) {
    for (auto& c : channels)
      if (c.name == name) return &c;
    return nullptr;
  }
};

// What every stage knows about the frame it works on. Randomness is keyed by
// (stream, frame, element): the sensor's noise stream (engine/noise_stream.hpp,
// from the seed and the manager's and sensor's names), so results never
// depend on devices, threads or the other sensors of the rig.
struct FilterContext {
  Device* device = nullptr;
  SensorId sensor = 0;  // index in its manager: for bookkeeping, never for noise
  uint64_t frame = 0;
  uint64_t stream = 0;  // the sensor's noise stream: key every draw with it
  double start = 0, end = 0;
};

class Filter {
public:
  virtual ~Filter() = default;
  virtual std::string name() const = 0;
};

class DeviceFilter : public Filter {
public:
  // Runs on the device worker's thread; enqueue on ctx.device->queue().
  virtual void enqueue(DeviceFrame& frame, const FilterContext& ctx) = 0;
};

class HostFilter : public Filter {
public:
  // Runs on the device worker's thread after download, in frame order.
  virtual void apply(Frame& frame, const FilterContext& ctx) = 0;
};

// An access point in the middle of the host chain: users read the frame as
// it was at this stage. Delivered at the frame's availability time.
class Tap : public HostFilter {
public:
  explicit Tap(std::string name) : point_(std::make_shared<AccessPoint>(std::move(name))) {}
  std::string name() const override { return "tap " + point_->name(); }
  void apply(Frame&, const FilterContext&) override {}  // the worker copies the frame here
  const std::shared_ptr<AccessPoint>& point() const { return point_; }

private:
  std::shared_ptr<AccessPoint> point_;
};

}  // namespace sensorcl
