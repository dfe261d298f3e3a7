#pragma once
// Sensors: what every sensor has (mount, timing, filter chain, output) and
// the interface of ray-traced sensors. One sensor per file under sensors/.
//
// Timing of frame k (simulated seconds): it collects over
//   [start_k, start_k + window],  start_k = offset + k / rate,
// is stamped with that interval, and becomes available to the user at
//   start_k + window + lag.
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/engine/filter.hpp"

namespace sensorcl {

class SensorManager;
struct RenderContext;  // engine/device_frame.hpp (<sensorcl/opencl.hpp>)

struct SENSORCL_API SensorTiming {
  double rate = 10.0;   // Hz, > 0
  double lag = 0.0;     // s, >= 0
  double window = 0.0;  // collection window, s, 0 <= window <= 1 / rate
  double offset = 0.0;  // start of frame 0, s
};

struct SENSORCL_API Mount {
  BodyId body = 0;
  Pose pose;  // sensor-to-body
};

class SENSORCL_API Sensor {
public:
  enum class Kind { RayTraced, Lockstep };

  Sensor(std::string name, Mount mount, SensorTiming timing);
  virtual ~Sensor() = default;
  Sensor(const Sensor&) = delete;
  Sensor& operator=(const Sensor&) = delete;

  virtual Kind kind() const = 0;
  // Throws sensorcl::Error naming the sensor for impossible parameters.
  virtual void validate() const;

  const std::string& name() const { return name_; }
  // The frame id its frames carry (Frame::frame_id, for TF): the name unless
  // set. Set it before the manager's first update() (frames read it).
  const std::string& frame_id() const { return frame_id_.empty() ? name_ : frame_id_; }
  void set_frame_id(std::string frame_id) { frame_id_ = std::move(frame_id); }
  const Mount& mount() const { return mount_; }
  const SensorTiming& timing() const { return timing_; }
  SensorId id() const { return id_; }
  // Key of every random number this sensor draws (engine/noise_stream.hpp);
  // set when it is added to a manager.
  uint64_t noise_stream() const { return noise_stream_; }

  double frame_start(uint64_t k) const { return timing_.offset + static_cast<double>(k) / timing_.rate; }
  double frame_end(uint64_t k) const { return frame_start(k) + timing_.window; }
  double frame_available(uint64_t k) const { return frame_end(k) + timing_.lag; }

  // Appends a stage. Device filters must all come before host filters. A
  // device filter that the chain's last one fuses with
  // (DeviceFilter::fused_with) replaces that one by the fused filter, so
  // device_filters() may hold fewer filters than were added.
  // The chain is fixed at its manager's first update() (device workers
  // read it from then on): later calls throw sensorcl::Error.
  Sensor& add_filter(std::shared_ptr<Filter> filter);
  // An access point at the current end of the host chain (fixed as above).
  std::shared_ptr<AccessPoint> add_access_point(const std::string& name);
  const std::vector<std::shared_ptr<DeviceFilter>>& device_filters() const { return device_filters_; }
  const std::vector<std::shared_ptr<HostFilter>>& host_filters() const { return host_filters_; }

  // The final stage: every frame, in order.
  AccessPoint& output() { return *output_; }
  const std::shared_ptr<AccessPoint>& output_ptr() const { return output_; }

private:
  friend class SensorManager;
  std::string name_;
  std::string frame_id_;  // empty: the name
  Mount mount_;
  SensorTiming timing_;
  SensorId id_ = 0;
  uint64_t noise_stream_ = 0;
  const SensorManager* manager_ = nullptr;  // the one it was added to
  bool running_ = false;                     // that manager has started: the chain is fixed
  void check_chain_open(const char* what) const;
  std::vector<std::shared_ptr<DeviceFilter>> device_filters_;
  std::vector<std::shared_ptr<HostFilter>> host_filters_;
  std::shared_ptr<AccessPoint> output_;
};

class SENSORCL_API RayTracedSensor : public Sensor {
public:
  using Sensor::Sensor;
  Kind kind() const override { return Kind::RayTraced; }
  // Work estimate for the scheduler.
  virtual uint64_t rays_per_frame() const = 0;
  // True for sensors that fire across their collection window (rolling
  // scans): the current top level is then the window's motion top level, in
  // which moving instances are met at their pose of each ray's moment
  // (scl_trace_at in kernels/raycast.h). Otherwise it is the frame start's.
  virtual bool samples_window() const { return false; }
  // Enqueues the generating kernel(s); fills `out` with device channels.
  // Called on the worker thread of the one device this sensor runs on.
  virtual void generate(DeviceFrame& out, const RenderContext& ctx) = 0;
  // Turns the downloaded channels into the ones the frame publishes, on the
  // host, before the host filters: what follows from other channels or from
  // an element's index need not cross from the device (the lidar completes
  // its 8-float "points" from 3 device floats). The default keeps the frame.
  virtual void assemble(Frame& /*frame*/, const FilterContext& /*ctx*/) const {}
};

// A sensor fed in lockstep with the dynamics (GPS, IMU): host code, no device.
class SENSORCL_API LockstepSensor : public Sensor {
public:
  using Sensor::Sensor;
  Kind kind() const override { return Kind::Lockstep; }
  // Called at every SensorManager::update() with the mount body's state;
  // the sensor keeps what its collection windows need.
  virtual void on_step(double t, const BodyState& body, const WorldView& world) = 0;
  // Builds frame k once its window has closed; called once per frame, in order.
  virtual Frame make_frame(uint64_t k, const FilterContext& ctx) = 0;
};

}  // namespace sensorcl
