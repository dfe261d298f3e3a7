#include "bench/drive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "sensorcl/scene/procedural.hpp"

namespace sensorcl::bench {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
int steps_for(double seconds, double dt) { return static_cast<int>(std::lround(seconds / dt)); }
}  // namespace

Drive::Drive(const Scene& scene, DeviceSet& devices, const DriveSpec& spec) : spec_(spec), devices_(devices) {
  vehicle_ = world_.add_vehicle(spec.start, BicycleParams{});
  world_.set_vehicle_input(vehicle_, spec.speed, 0.0);
  manager_ = std::make_unique<SensorManager>(scene, world_, devices, ManagerOptions{.seed = spec.seed});
}

void Drive::add(std::shared_ptr<Sensor> sensor) {
  sensor->output().set_history(1);
  manager_->add_sensor(sensor);
  sensors_.push_back(std::move(sensor));
}

void Drive::step() {
  world_.step(spec_.dt);
  if (hook_) hook_(world_.time());
  manager_->update();
}

DriveResult Drive::run() {
  const auto t_setup = Clock::now();
  for (int i = 0, n = steps_for(spec_.warmup_seconds, spec_.dt); i < n; ++i) step();
  manager_->flush();
  std::vector<uint64_t> delivered0;
  for (const auto& s : sensors_) delivered0.push_back(s->output().delivered());
  DriveResult r;
  r.setup_seconds = seconds_since(t_setup);
  if (timed_start_) timed_start_();

  const int steps = steps_for(spec_.sim_seconds, spec_.dt);
  const auto t0 = Clock::now();
  for (int i = 0; i < steps; ++i) step();
  manager_->flush();
  r.measurement.wall_seconds = seconds_since(t0);
  r.measurement.sim_seconds = steps * spec_.dt;
  r.measurement.devices = devices_.size();
  for (size_t i = 0; i < sensors_.size(); ++i) {
    const uint64_t frames = sensors_[i]->output().delivered() - delivered0[i];
    r.frames += frames;
    if (const auto* rt = dynamic_cast<const RayTracedSensor*>(sensors_[i].get()))
      r.measurement.rays += double(frames) * double(rt->rays_per_frame());
  }
  r.plan = manager_->plan().describe();
  return r;
}

Pose reference_start(const ReferenceSceneInfo& info, double seconds, double speed) {
  constexpr double kStartX = -20.0;
  const double path_end = kStartX + speed * seconds + 2.0;
  float ground = -1e30f;
  for (double x = kStartX - 2.0; x <= path_end; x += 0.5)
    for (double y = -3.0; y <= 3.0; y += 0.5) ground = std::max(ground, info.ground_height(float(x), float(y)));
  Pose start;
  start.position = {kStartX, 0.0, ground + 2.0};
  return start;
}

}  // namespace sensorcl::bench
