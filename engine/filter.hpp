#pragma once
// Filters: the stages of a sensor's chain after its generating kernel.
//
//   generate (kernel) -> DeviceFilter ... -> download -> HostFilter ... -> output
//
// Device filters (their frame type and the OpenCL API come with
// <sensorcl/opencl.hpp>) enqueue kernels on the sensor's device queue, working on the
// frame's device buffers with no host round trip between them. Host filters
// (file writers, JPEG, taps) run on the downloaded frame. A custom filter is
// one class deriving from DeviceFilter or HostFilter, added with
// Sensor::add_filter(); nothing else needs registering.
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/access_point.hpp"
#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/frame.hpp"

namespace sensorcl {

class Device;
struct DeviceChannel;  // DeviceChannel, DeviceFrame: engine/device_frame.hpp (<sensorcl/opencl.hpp>)
struct DeviceFrame;

// What every stage knows about the frame it works on. Randomness is keyed by
// (stream, frame, element): the sensor's noise stream (engine/noise_stream.hpp,
// from the seed and the manager's and sensor's names), so results never
// depend on devices, threads or the other sensors of the rig.
struct SENSORCL_API FilterContext {
  Device* device = nullptr;
  SensorId sensor = 0;  // index in its manager: for bookkeeping, never for noise
  uint64_t frame = 0;
  uint64_t stream = 0;  // the sensor's noise stream: key every draw with it
  double start = 0, end = 0;
};

class SENSORCL_API Filter {
public:
  virtual ~Filter() = default;
  virtual std::string name() const = 0;
};

class SENSORCL_API DeviceFilter : public Filter {
public:
  // Runs on the device worker's thread; enqueue on ctx.device->queue().
  virtual void enqueue(DeviceFrame& frame, const FilterContext& ctx) = 0;
  // One filter doing this one and then `next` in a single pass, with the
  // same output, where this filter knows how (the camera's noise filters
  // take an encoding after them: the image is read and written once); null
  // otherwise. Sensor::add_filter asks the chain's last device filter, so a
  // chain fuses as it is built; the fused filter's name() names both.
  virtual std::shared_ptr<DeviceFilter> fused_with(const DeviceFilter& next) const {
    (void)next;
    return nullptr;
  }
};

class SENSORCL_API HostFilter : public Filter {
public:
  // Runs on the device worker's thread after download, in frame order.
  virtual void apply(Frame& frame, const FilterContext& ctx) = 0;
};

// An access point in the middle of the host chain: users read the frame as
// it was at this stage. Delivered at the frame's availability time.
class SENSORCL_API Tap : public HostFilter {
public:
  explicit Tap(std::string name) : point_(std::make_shared<AccessPoint>(std::move(name))) {}
  std::string name() const override { return "tap " + point_->name(); }
  void apply(Frame&, const FilterContext&) override {}  // the worker copies the frame here
  const std::shared_ptr<AccessPoint>& point() const { return point_; }

private:
  std::shared_ptr<AccessPoint> point_;
};

}  // namespace sensorcl
