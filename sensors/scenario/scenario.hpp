#pragma once
// Scenarios: a scene, the bodies that move in it, a rig of sensors and how to
// run them, read from a versioned JSON file ({"sensorcl": 1, ...}).
//
// Every key is documented in schema/sensorcl-1.schema.json; the README's
// "Scenario files" section walks through one. In short:
//
//   scene    "reference": build_reference_scene(seed); "materials"; "objects":
//            a procedural shape (plane, box, sphere, cylinder, cone) or a mesh
//            file (relative to the scenario's folder; scale, up axis), with a
//            pose, material, class and instance ids, optionally carried by a body.
//   bodies   "fixed", "actor" (constant velocity), "vehicle" (kinematic
//            bicycle: constant "inputs", a "path" of waypoints followed by pure
//            pursuit at a speed, or "replay_csv" of timed poses).
//   rig      inline {"sensors": [...]} or the path of a rig file. A sensor has
//            name, type, preset, mount (body, xyz_m, rpy_deg or
//            quaternion_wxyz), timing (rate_hz, lag_s, window_s, offset_s),
//            params, noise, filters and outputs; defaults are the C++ structs'.
//   run      duration_s, step_s, seed, devices, out, formats, mcap_compression, mcap_images.
//
// Poses: xyz_m in metres; rpy_deg = roll, pitch, yaw in degrees about the
// fixed x, y, z axes (R = Rz(yaw) Ry(pitch) Rx(roll), as ROS); or
// quaternion_wxyz. "xy_m" with "z_above_ground_m" places a pose on the
// reference scene's terrain.
//
// Errors: sensorcl::Error whose where() is "<file>: <JSON pointer>" (or
// "<file>:<line>:<column>" for malformed JSON) and whose reason says what
// was expected: unknown keys, wrong types, values out of range, missing
// files and unknown body, material or preset names all fail; nothing is
// silently ignored.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/base/pose.hpp"
#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/ros2_messages.hpp"

namespace sensorcl {

// MCAP chunk compression of a run ("run": "mcap_compression").
enum class McapCompression { None, Zstd };

// How the command line runs a scenario ("run" in the file).
struct SENSORCL_API ScenarioRunSettings {
  double duration_s = 10.0;            // simulated seconds, > 0
  double step_s = 0.01;                // world step, > 0
  uint64_t seed = 1;                   // every sensor's noise
  unsigned devices = 0;                // use the first N OpenCL devices; 0: all
  std::filesystem::path out = "out";   // output folder (relative to the working directory)
  bool write_files = true;             // per-sensor files and manifest.csv
  bool write_mcap = true;              // DIR/run.mcap
  McapCompression mcap_compression = McapCompression::None;  // "none" or "zstd"
  // 8-bit images as "raw" Image, or "png" / "jpeg" CompressedImage.
  ros2::ImageFormat mcap_images = ros2::ImageFormat::Raw;
};

// What each vehicle does between steps.
struct SENSORCL_API PathFollower {
  std::vector<Eigen::Vector2d> waypoints;  // world x, y, m
  double speed = 0;                        // m/s
  double lookahead = 5;                    // m, pure pursuit
  bool loop = false;                       // back to the first waypoint after the last
  double wheelbase = 2.7;
};

struct SENSORCL_API ScenarioBody {
  std::string name;
  BodyId id = 0;
  std::string type;                     // "fixed", "actor", "vehicle"
  std::shared_ptr<PathFollower> path;   // vehicles following a path
  size_t path_target = 0;               // index of the waypoint being approached
};

struct SENSORCL_API ScenarioSensor {
  std::shared_ptr<Sensor> sensor;
  std::string type;  // "lidar", "camera", "depth_camera", "gps", "imu", "magnetometer"
  std::string body;  // name of the body it is mounted on
  bool files = true, mcap = true;  // which of the run's formats record it
  uint32_t preview_every = 10;     // depth cameras: an 8-bit PNG preview of every Nth frame (0: none)
};

// A mesh or shape instance that moves with a body.
struct SENSORCL_API ScenarioAttachment {
  InstanceId instance = 0;
  BodyId body = 0;
  Pose offset;  // instance-to-body
};

class SENSORCL_API Scenario {
public:
  std::filesystem::path file;  // where it was read from
  Scene scene;
  World world;
  std::vector<ScenarioBody> bodies;
  std::vector<ScenarioSensor> sensors;
  std::vector<ScenarioAttachment> attachments;
  ScenarioRunSettings run;

  const ScenarioBody& body(const std::string& name) const;  // Error if unknown
  // Steers every path-following vehicle (pure pursuit), then steps the world.
  void step(double dt);
};

// Reads a scenario file and builds its scene, bodies and sensors (no device
// is opened). Throws sensorcl::Error as the top of this file says.
// A non-empty `rig` (a rig file) replaces the file's own "rig".
SENSORCL_API std::unique_ptr<Scenario> load_scenario(const std::filesystem::path& file,
                                                     const std::filesystem::path& rig = {});

// Checks a scenario or rig file (told apart by their keys: a rig has
// "sensors" at the top) without running it: a scenario is loaded as by
// load_scenario; a rig's sensors are built on a placeholder body. Returns a
// one-line description ("scenario: 7 sensors, 2 bodies"); throws as above.
SENSORCL_API std::string validate_file(const std::filesystem::path& file);

// One sensor entry of a rig ($defs/sensor: type or preset, name, mount,
// timing, params, noise, filters, outputs) as JSON text, built as a scenario
// builds it: preset merged, every key read and checked, filters added. Its
// mount may name any body: the sensor is mounted on `body`. Errors are
// sensorcl::Error at "<where>: <JSON pointer>". (The Python module's
// sensor constructors: one reader for files and keyword arguments.)
SENSORCL_API ScenarioSensor sensor_from_json(const std::string& entry, BodyId body,
                                             const std::string& where = "sensor");
// One filter entry ($defs/filter) as JSON text, errors as above.
SENSORCL_API std::shared_ptr<Filter> filter_from_json(const std::string& entry, const std::string& where = "filter");
// Preset names, in order, and one preset as pretty-printed JSON (the keys a
// sensor entry takes: "type", "params", "noise", "timing"); Error if unknown.
SENSORCL_API std::vector<std::string> preset_names();
SENSORCL_API std::string preset_json(const std::string& name);

}  // namespace sensorcl
