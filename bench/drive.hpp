#pragma once
// The timed simulation every scaling study runs: a kinematic-bicycle vehicle
// driving straight along +x through a scene at constant speed, dynamics
// stepped at 100 Hz, sensors mounted on it (or anywhere) and rendered by the
// SensorManager on the given devices. Timing follows the engine study: a
// short warm-up (kernel builds or PoCL cache loads, uploads, worker start),
// a flush, then `sim_seconds` of stepping, updates and the final flush.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "bench/report.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"

namespace sensorcl::bench {

struct DriveSpec {
  double sim_seconds = 10.0;
  double warmup_seconds = 0.1;
  double dt = 0.01;      // dynamics step, s
  double speed = 10.0;   // m/s along +x
  Pose start;            // vehicle pose at t = 0
  uint64_t seed = 1;
};

struct DriveResult {
  Measurement measurement;  // the timed segment
  double setup_seconds = 0; // manager construction and warm-up
  uint64_t frames = 0;      // delivered by all sensors in the timed segment
  std::string plan;         // the scheduler's plan
};

class Drive {
public:
  Drive(const Scene& scene, DeviceSet& devices, const DriveSpec& spec);

  BodyId vehicle() const { return vehicle_; }
  World& world() { return world_; }
  SensorManager& manager() { return *manager_; }
  // Adds a sensor; ray-traced ones count rays_per_frame() per delivered frame.
  // Its output keeps only the newest frame (studies do not read frames).
  void add(std::shared_ptr<Sensor> sensor);
  // Called after every dynamics step (lockstep work a study wants timed).
  void on_step(std::function<void(double t)> hook) { hook_ = std::move(hook); }
  // Called once after the warm-up's flush, right before the timed segment
  // starts (a study snapshots its counters there: kernel times, CPU time).
  void on_timed_start(std::function<void()> hook) { timed_start_ = std::move(hook); }

  DriveResult run();

private:
  void step();

  DriveSpec spec_;
  DeviceSet& devices_;
  World world_;
  BodyId vehicle_ = 0;
  std::unique_ptr<SensorManager> manager_;
  std::vector<std::shared_ptr<Sensor>> sensors_;
  std::function<void(double)> hook_;
  std::function<void()> timed_start_;
};

// A vehicle start 2 m above the highest ground of the reference scene along
// the path it drives in `seconds` (so it never sinks into a hill).
Pose reference_start(const ReferenceSceneInfo& info, double seconds, double speed = 10.0);

}  // namespace sensorcl::bench
