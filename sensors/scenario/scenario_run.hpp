#pragma once
// Running a scenario as `sensorcl run` does: open the devices, add the rig to
// a SensorManager, step the world from t = 0 to the duration (an update at
// t = 0 and after every step, flush at the end) and record every delivered
// frame, in delivery order:
//
//   --format files   DIR/manifest.csv (sensor,frame,start_s,end_s,available_s,file)
//                    lidar         DIR/<sensor>/<k:06d>.pcd (binary PCD, sensors/pointcloud_io.hpp)
//                    camera        DIR/<sensor>/<k:06d>.png ("rgba8" as RGB) or .exr ("color")
//                    depth camera  DIR/<sensor>/<k:06d>.exr (range, m) and a .png preview
//                                  of every preview_every-th frame
//                    gps           DIR/<sensor>.csv frame,t,latitude_deg,longitude_deg,altitude_m,east_m,north_m,up_m
//                    imu           DIR/<sensor>.csv t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z
//                    magnetometer  DIR/<sensor>.csv t,field_x_T,field_y_T,field_z_T
//                    cameras also DIR/<sensor>/camera_info.yaml
//   --format mcap    DIR/run.mcap (sensors/mcap_recorder.hpp: ROS 2 messages, /tf, /tf_static)
//                    and DIR/mcap_topics.csv (topic,messages: what the recorder wrote)
//   always           DIR/plan.txt (sensors, the device plan, frames per device)
//
// Frame files of an earlier run in DIR/<sensor>/ are removed first, so the
// folder matches the manifest. Outputs depend only on the scenario and the
// seed, not on the number of devices: byte-identical files on 1 or N devices.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/frame.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"

namespace sensorcl {

// Overrides of the file's "run" (the command line's options); unset: the file's.
struct SENSORCL_API ScenarioRunOptions {
  std::optional<double> seconds;
  std::optional<uint64_t> seed;
  std::optional<unsigned> devices;
  std::optional<std::filesystem::path> out;
  std::optional<bool> files, mcap;
  bool progress = false;  // a progress line on stderr about once a wall second
  // Called with every delivered frame, in delivery order, after it is recorded.
  std::function<void(const Frame&)> on_frame;
  // The same, with the shared frame (kept without a copy: the Python module).
  std::function<void(const std::shared_ptr<const Frame>&)> on_shared_frame;
  // Devices of other processes, planned after this one's (ManagerOptions).
  std::shared_ptr<RemoteDevices> remote_devices;
  // Polled by run_scenario before every step: true ends the run there, as
  // its duration would (the frames due until then are delivered, every file
  // closes complete). `sensorcl run` sets it from SIGINT and SIGTERM.
  std::function<bool()> stop;
};

struct SENSORCL_API SensorRunSummary {
  std::string name, type;
  double rate_hz = 0;
  uint64_t frames = 0;
};

struct SENSORCL_API ScenarioRunSummary {
  std::filesystem::path out;
  uint64_t seed = 0;
  double simulated_s = 0, wall_s = 0;
  double real_time_factor = 0;  // simulated / wall seconds of the stepping loop
  double duration_s = 0;        // simulated seconds the run was to take
  bool stopped = false;         // it finished before duration_s (ScenarioRunOptions::stop, or finish() early)
  std::vector<SensorRunSummary> sensors;
  std::string plan;  // SensorManager::plan().describe()
  std::vector<DeviceReport> devices;
  std::map<std::string, uint64_t> mcap_messages;  // per topic; empty without MCAP
  // The summary as `sensorcl run` prints it.
  std::string describe() const;
};

// Runs `scenario` once (it is consumed: its world has advanced afterwards),
// for its duration or until options.stop says so. Errors in the run (a device failing, a disk full) throw sensorcl::Error
// after the frames delivered so far were written.
SENSORCL_API ScenarioRunSummary run_scenario(Scenario& scenario, const ScenarioRunOptions& options = {});

// run_scenario one step at a time, for callers that take frames between
// steps (the Python module's generator). The constructor opens the devices
// and the outputs and makes the update at t = 0; each step() advances the
// world by one step and updates; finish() flushes, closes the outputs and
// writes plan.txt. run_scenario is exactly
//   ScenarioRun run(scenario, options);
//   while (!run.done() && !(options.stop && options.stop())) run.step();
//   return run.finish();
// so both give the same bytes. Destroyed unfinished (an error, a caller that
// stops early), it closes what was written so far, as run_scenario does on
// an error.
class SENSORCL_API ScenarioRun {
public:
  ScenarioRun(Scenario& scenario, const ScenarioRunOptions& options = {});
  ~ScenarioRun();
  ScenarioRun(const ScenarioRun&) = delete;
  ScenarioRun& operator=(const ScenarioRun&) = delete;

  bool done() const;      // every step taken
  void step();            // Error after done() or finish()
  double time() const;    // simulated seconds so far
  double duration() const;  // simulated seconds of the whole run
  ScenarioRunSummary finish();  // once; the steps not taken are not taken

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sensorcl
