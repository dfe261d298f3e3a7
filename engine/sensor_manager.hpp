#pragma once
// The sensor manager: sensors on bodies, scheduled in frequency groups onto
// device workers, rendered asynchronously while the dynamics steps on.
//
//   World world;  Scene scene;  DeviceSet devices = DeviceSet::open();
//   SensorManager manager(scene, world, devices, {.seed = 7});
//   manager.add_sensor(camera);                     // before the first update
//   for (...) { world.step(dt); manager.update(); } // after every step
//
// update() records the bodies' states, submits every frame whose collection
// window has closed (with interpolated sensor poses and scene snapshots at
// the window's start and end; one top level for all moments when nothing
// is attached to a body) and delivers to access points every frame whose
// availability time (start + window + lag) has come. It blocks only when a
// due frame is not finished yet, so outputs never depend on wall-clock speed
// and are byte-identical for any number of devices.
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/engine/progress.hpp"
#include "sensorcl/engine/scheduler.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/scene/scene.hpp"

namespace sensorcl {

class DeviceSet;
class RenderQueue;    // engine/device_worker.hpp: internal
class RemoteDevices;  // engine/remote_render.hpp: devices of other processes
struct FrameOutput;
struct SceneSnapshot;

struct SENSORCL_API ManagerOptions {
  uint64_t seed = 1;  // global seed of every sensor's noise
  // Names this manager's noise streams (a vehicle's name, say): managers with
  // different names and the same seed draw independent noise. Each sensor's
  // stream is keyed by (seed, name, sensor name): engine/noise_stream.hpp.
  std::string name = {};
  // The most frames one update() may queue for one sensor. A clock that
  // jumps further (World::step(1e9), a user's WorldView restarting at
  // another epoch) is rejected with an Error before anything is recorded,
  // so memory stays bounded and the manager keeps what it had: step the
  // world in smaller steps, or raise this bound for a long-lagged rig.
  uint64_t max_frames_per_update = 10000;
  // Called with the run's progress at the first update(), then at most every
  // progress_interval wall seconds (0: every update), and at every flush();
  // on the caller's thread (engine/progress.hpp). Empty: never.
  ProgressCallback progress = {};
  double progress_interval = 1.0;  // s of wall time, finite and >= 0
  // Devices of other processes (the MPI mode of `sensorcl run`): planned
  // after the DeviceSet's, as if they were local. Null: local devices only.
  // The interface is internal (engine/remote_render.hpp, not installed).
  std::shared_ptr<RemoteDevices> remote_devices = {};
};

struct SENSORCL_API DeviceReport {
  std::string device;
  uint64_t frames_rendered = 0;
  uint64_t scene_updates = 0;  // top levels uploaded
};

class SENSORCL_API SensorManager {
public:
  SensorManager(const Scene& scene, const WorldView& world, DeviceSet& devices, ManagerOptions options = {});
  ~SensorManager();  // frames still in flight are abandoned; nothing blocks for long
  SensorManager(const SensorManager&) = delete;
  SensorManager& operator=(const SensorManager&) = delete;

  // Sensors and attachments are fixed at the first update(). Sensor names
  // are unique within a manager: they key the sensors' noise.
  SensorId add_sensor(std::shared_ptr<Sensor> sensor);
  void attach_instance(InstanceId instance, BodyId body, const Pose& offset = {});

  // Error (naming the body) if a tracked body's state from the WorldView is
  // not finite or has a zero quaternion; nothing of that step is submitted,
  // frames before it stay deliverable and the manager usable.
  void update();
  // Waits for every submitted frame and delivers those already due.
  void flush();

  const Plan& plan();  // computed at the first update (or now)
  std::vector<DeviceReport> report() const;
  double time() const { return last_time_; }
  size_t sensor_count() const { return sensors_.size(); }
  Sensor& sensor(SensorId id) const;

private:
  struct Sample {
    double time;
    std::vector<BodyState> states;  // per tracked body
  };
  struct Pending;  // a submitted frame: its promise of a FrameOutput (sensor_manager.cpp)
  struct Attachment {
    InstanceId instance;
    BodyId body;
    Pose offset;
  };

  void start();
  void record_sample();
  void check_frames_due(double now) const;
  size_t tracked_index(BodyId body) const;
  BodyState state_at(BodyId body, double t) const;
  std::shared_ptr<const SceneSnapshot> snapshot_at(double t);
  std::shared_ptr<const SceneSnapshot> motion_snapshot(double t0, double t1);
  std::vector<Eigen::Affine3f> transforms_at(double t) const;
  void submit_due_frames();
  void deliver_due_frames(double now, bool wait_all);
  void deliver(Pending& p);
  void prune_history();
  void log_plan() const;
  void report_progress(bool final);

  const Scene& scene_;
  const WorldView& world_;
  DeviceSet& devices_;
  ManagerOptions options_;
  std::vector<std::string> remote_labels_;  // options_.remote_devices->labels(), read once
  std::vector<std::shared_ptr<Sensor>> sensors_;
  std::vector<Attachment> attachments_;
  std::vector<BodyId> tracked_;  // bodies whose states are recorded
  std::vector<Eigen::Affine3f> static_transforms_;
  Sample initial_;  // all bodies at construction, until start()
  std::deque<Sample> history_;
  std::map<double, std::shared_ptr<const SceneSnapshot>> snapshots_;
  std::shared_ptr<const SceneSnapshot> static_snapshot_;
  std::map<std::pair<double, double>, std::shared_ptr<const SceneSnapshot>> motion_snapshots_;
  uint64_t next_snapshot_key_ = 0;
  std::vector<uint64_t> next_frame_;  // per sensor
  std::unique_ptr<std::deque<Pending>> pending_;  // in availability order
  bool started_ = false;
  bool plan_ready_ = false;
  double last_time_ = 0;
  Plan plan_;
  ProgressClock progress_clock_;
  size_t device_count() const;  // local and remote
  std::string device_label(size_t d) const;
  std::vector<std::unique_ptr<RenderQueue>> workers_;  // per planned device; last: destroyed first
};

}  // namespace sensorcl
