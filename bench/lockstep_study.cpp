// Study `lockstep`: what the host-side lockstep sensors cost a 1 kHz dynamics
// loop. A kinematic-bicycle car drives a 25 m circle at 8 m/s, the world
// steps at 1 kHz and SensorManager::update() runs after every step. Rigs:
//
//   bare        world.step() only
//   manager     + update() of a manager with no sensors
//   gps         + 1 GPS, 10 Hz, white + Gauss-Markov noise
//   imu x10     + 10 IMUs, 1 kHz, the report's Figure 6.1 noise (accelerometer
//               white + random walk, gyroscope white), lever arms
//   rig         10 IMUs + 1 GPS (the case)
//
// Costs are wall seconds per simulated second above `bare`; the sensors'
// share of the rig (manager and sensors, everything update() does) is
//   lockstep-overhead = (T_rig - T_bare) / simulated seconds
// (target < 0.01: 1% of a second of wall time per simulated second). Per
// sample: (T_imu - T_manager) / IMU frames, (T_gps - T_manager) / GPS frames
// (a GPS also records a sample at every step). Best of `reps` runs after a
// warm-up: the machine is shared, the minimum is the least disturbed run.
// Frames are read the way a user reading the newest one would: each access
// point keeps one frame (set_history(1)). Writes lockstep.csv/.png/.md
// through StudyReport.
#include <chrono>
#include <cmath>
#include <functional>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>
#include <vector>

#include "bench/report.hpp"
#include "bench/study.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"

namespace sensorcl::bench {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kDt = 0.001;  // 1 kHz dynamics

struct Rig {
  const char* name;
  bool manager;
  int imus;
  bool gps;
};

struct Result {
  std::string rig;
  int imus = 0, gps = 0;
  double simulated = 0, wall = 0;
  uint64_t imu_frames = 0, gps_frames = 0;
};

ImuParams figure_6_1() {
  ImuParams p;
  p.accel.noise.noise_stddev = Eigen::Vector3d::Constant(0.0075);
  p.accel.noise.random_walk_stddev = Eigen::Vector3d::Constant(0.001);
  p.accel.noise.random_walk_time = 0.1;
  p.gyro.noise.noise_stddev = Eigen::Vector3d::Constant(0.001);
  return p;
}

// One timed run: wall seconds of the step loop only (set-up excluded).
Result run_rig(const Rig& rig, DeviceSet& devices, double seconds, uint64_t seed) {
  World world;
  const double wheelbase = BicycleParams{}.wheelbase;
  Pose start;
  start.position = {25, 0, 0.5};
  start.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ());
  const BodyId car = world.add_vehicle(start, BicycleParams{});
  world.set_vehicle_input(car, 8.0, std::atan(wheelbase / 25.0));
  Scene scene;
  std::unique_ptr<SensorManager> manager;
  std::vector<std::shared_ptr<Sensor>> imus, gpss;
  if (rig.manager) {
    manager = std::make_unique<SensorManager>(scene, world, devices, ManagerOptions{.seed = seed});
    for (int i = 0; i < rig.imus; ++i) {
      Pose m;
      m.position = {0.3 * i, 0.1 * (i % 3), 1.0};  // lever arms
      m.orientation = Eigen::AngleAxisd(0.2 * i, Eigen::Vector3d::UnitZ());
      imus.push_back(std::make_shared<Imu>("imu" + std::to_string(i), Mount{car, m}, SensorTiming{.rate = 1000},
                                           figure_6_1()));
    }
    if (rig.gps) {
      GpsParams g;
      g.noise.noise_stddev = {0.5, 0.5, 1.0};
      g.noise.markov_stddev = {1.0, 1.0, 2.0};
      g.noise.markov_time = 30;
      Pose m;
      m.position = {0, 0, 1.5};
      gpss.push_back(std::make_shared<Gps>("gps", Mount{car, m}, SensorTiming{.rate = 10, .lag = 0.1}, g));
    }
    for (auto& s : imus) manager->add_sensor(s);
    for (auto& s : gpss) manager->add_sensor(s);
    for (auto& s : imus) s->output().set_history(1);
    for (auto& s : gpss) s->output().set_history(1);
  }
  const auto steps = static_cast<long long>(std::llround(seconds / kDt));
  const auto t0 = Clock::now();
  if (manager) manager->update();
  for (long long i = 0; i < steps; ++i) {
    world.step(kDt);
    if (manager) manager->update();
  }
  if (manager) manager->flush();
  Result r;
  r.wall = std::chrono::duration<double>(Clock::now() - t0).count();
  r.rig = rig.name;
  r.imus = rig.imus;
  r.gps = rig.gps;
  r.simulated = world.time();
  for (auto& s : imus) r.imu_frames += s->output().delivered();
  for (auto& s : gpss) r.gps_frames += s->output().delivered();
  return r;
}

}  // namespace

int run_lockstep(const StudyOptions& opt) {
  DeviceSet devices = open_one_device(opt);  // the manager needs one; lockstep sensors never use it

  const double seconds = opt.sim(20.0, 2.0);
  const int reps = opt.quick ? 3 : 5;
  const Rig rigs[] = {{"bare", false, 0, false},
                      {"manager", true, 0, false},
                      {"gps", true, 0, true},
                      {"imu x10", true, 10, false},
                      {"rig", true, 10, true}};
  std::vector<Result> best;
  for (const Rig& rig : rigs) {
    run_rig(rig, devices, std::min(seconds, 0.5), opt.seed);  // warm-up
    Result b;
    for (int r = 0; r < reps; ++r) {
      Result x = run_rig(rig, devices, seconds, opt.seed);
      if (r == 0 || x.wall < b.wall) b = x;
    }
    best.push_back(b);
  }
  auto find = [&](const char* name) -> const Result& {
    for (const auto& r : best)
      if (r.rig == name) return r;
    return best.front();
  };
  const Result &bare = find("bare"), &mgr = find("manager"), &gps = find("gps"), &imu = find("imu x10"),
               &rig = find("rig");
  auto per_sim = [](const Result& r) { return r.wall / r.simulated; };
  const double overhead = per_sim(rig) - per_sim(bare);
  const double imu_sample_us = (imu.wall - mgr.wall) / double(imu.imu_frames) * 1e6;
  const double gps_sample_us = (gps.wall - mgr.wall) / double(gps.gps_frames) * 1e6;
  const double gps_step_us = (gps.wall - mgr.wall) / (gps.simulated / kDt) * 1e6;
  const double manager_step_us = (mgr.wall - bare.wall) / (mgr.simulated / kDt) * 1e6;

  StudyReport report("lockstep", {"rig", "rig_index", "imus", "gps", "imu_frames", "gps_frames",
                                  "above_bare_per_sim_second"});
  std::cout << std::setprecision(4);
  for (size_t i = 0; i < best.size(); ++i) {
    const Result& r = best[i];
    report.add({r.rig, cell(uint64_t(i + 1)), cell(uint64_t(r.imus)), cell(uint64_t(r.gps)), cell(r.imu_frames),
                cell(r.gps_frames), cell(per_sim(r) - per_sim(bare))},
               Measurement{.sim_seconds = r.simulated, .wall_seconds = r.wall, .rays = 0, .devices = devices.size()});
    std::cout << r.rig << ": " << per_sim(r) << " wall s per simulated s (" << per_sim(r) - per_sim(bare)
              << " above bare)\n";
  }
  std::ostringstream intro, findings;
  intro << "A car on a 25 m circle, world at 1 kHz, update() after every step; " << seconds
        << " simulated seconds, best of " << reps << (opt.quick ? "; quick run" : "")
        << ". Wall seconds per simulated second; `above_bare_per_sim_second` is the rig's cost above `bare` "
           "stepping. No rays: the device is opened for the manager, lockstep sensors never use it.";
  findings << std::setprecision(4) << "Per IMU frame (on_step + make_frame + manager delivery): " << imu_sample_us
           << " us. Per GPS frame: " << gps_sample_us << " us (" << gps_step_us
           << " us per dynamics step, recording included). Manager with no sensors: " << manager_step_us
           << " us per step.\n\n    lockstep-overhead " << overhead
           << "   (10 IMUs at 1 kHz + 1 GPS; target < 0.01)";
  std::cout << "imu frame " << imu_sample_us << " us, gps frame " << gps_sample_us << " us (" << gps_step_us
            << " us per step), empty manager " << manager_step_us << " us per step\n"
            << "lockstep-overhead " << overhead << "\n";
  report.write_csv(opt.out);
  report.plot(opt.out, PlotSpec{.x = "rig_index", .y = "wall_per_sim_second", .series = "", .log_x = false, .log_y = true,
                                .title = "lockstep: 1 kHz dynamics loop, wall s per simulated s",
                                .x_label = "rig: 1 bare, 2 manager, 3 gps, 4 imu x10, 5 rig (imu x10 + gps)",
                                .y_label = "wall s per simulated s"});
  report.write_markdown(opt.out, intro.str(), findings.str());
  return 0;
}

}  // namespace sensorcl::bench
