// Scenario and rig files (sensors/scenario/): the parser against the schema
// both ways, every shipped file, presets against the C++ presets, defaults,
// errors naming the JSON path, poses, path following, and the command line.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <set>

#include <Eigen/Geometry>

#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/radar.hpp"
#include "sensorcl/sensors/magnetometer.hpp"
#include "sensorcl/sensors/scenario/json_reader.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"
#include "sensorcl/sensors/scenario/scenario_run.hpp"
#include "tests/mcap_support.hpp"
#include "tests/process.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
using sensorcl::test::TempDir;
namespace fs = std::filesystem;

namespace {

const fs::path kRoot = SENSORCL_SOURCE_DIR;

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A scenario that reaches every kind of object the schema defines.
const char* kAllKeys = R"({
  "sensorcl": 1, "description": "every key",
  "scene": {
    "reference": {"seed": 3},
    "atmosphere": {"fog_mor_m": 500, "fog_color_rgb": [0.7, 0.7, 0.75], "rain_mm_per_h": 2,
                   "snow_mm_per_h": 0},
    "materials": [{"name": "red", "albedo": [0.8, 0.1, 0.1], "lidar_reflectance": 0.6, "radar_reflectivity": 4,
                   "radar_exponent": 2}],
    "objects": [
      {"name": "ground", "plane": {"size_m": [50, 50], "segments": 2}, "material": "red", "class_id": 1, "instance_id": 2,
       "pose": {"xyz_m": [0, 0, 0], "rpy_deg": [0, 0, 0]}},
      {"name": "crate", "box": {"size_m": [1, 1, 1]}, "pose": {"xy_m": [3, 4], "z_above_ground_m": 0.5}},
      {"name": "ball", "sphere": {"radius_m": 0.5, "segments": 12, "rings": 6}, "body": "walker",
       "pose": {"xyz_m": [0, 0, 1], "quaternion_wxyz": [1, 0, 0, 0]}},
      {"name": "post", "cylinder": {"radius_m": 0.1, "height_m": 2, "segments": 8, "caps": false}},
      {"name": "cone", "cone": {"radius_m": 0.2, "height_m": 0.5, "segments": 8}},
      {"name": "mesh", "mesh": {"file": "box.obj", "scale": 0.01, "up_axis": "y"}}
    ]
  },
  "bodies": [
    {"name": "pole", "type": "fixed", "pose": {"xyz_m": [1, 2, 0]}},
    {"name": "walker", "type": "actor", "pose": {"xyz_m": [5, 0, 0]}, "velocity_mps": [1, 0, 0], "angular_velocity_degps": [0, 0, 10]},
    {"name": "car", "type": "vehicle", "wheelbase_m": 2.5, "max_steer_deg": 30, "pose": {"xyz_m": [0, 0, 0.5]},
     "inputs": {"speed_mps": 2, "steering_deg": 5}},
    {"name": "bot", "type": "vehicle", "path": {"waypoints_m": [[0, 0], [10, 0], [10, 10]], "speed_mps": 2, "lookahead_m": 3, "loop": true}},
    {"name": "ghost", "type": "vehicle", "replay_csv": "poses.csv"}
  ],
  "rig": {"description": "all sensor types", "sensors": [
    {"name": "lidar", "type": "lidar", "frame_id": "lidar_link",
     "mount": {"body": "car", "xyz_m": [0, 0, 2], "rpy_deg": [0, 0, 0]},
     "timing": {"rate_hz": 10, "lag_s": 0.01, "window_s": 0.1, "offset_s": 0},
     "params": {"columns": 90, "channels": 4, "hfov_deg": 360, "scan_direction": "anticlockwise", "vfov_min_deg": -10,
                "vfov_max_deg": 10, "elevations_deg": [-10, -3, 3, 10], "min_range_m": 0.5, "max_range_m": 80,
                "beam_shape": "elliptical", "sample_radius": 2, "h_divergence_mrad": 3, "v_divergence_mrad": 2,
                "beam_sigma": 0.5, "return_mode": "dual", "range_resolution_m": 0.2, "intensity_threshold": 0.01,
                "falloff_range_m": 50, "pulse_width_ns": 10, "fog_threshold": 0.02, "beam_diameter_mm": 12},
     "noise": {"range_m": 0.02, "intensity": 0.01, "azimuth_deg": 0.01, "elevation_deg": 0.01},
     "outputs": {"files": true, "mcap": true, "preview_every": 0}},
    {"name": "cam", "type": "camera", "mount": {"body": "car", "xyz_m": [1, 0, 1.5], "quaternion_wxyz": [1, 0, 0, 0]},
     "params": {"width_px": 64, "height_px": 32, "supersample": 2, "max_range_m": 500, "shadow_eps": 1e-4,
                "channels": ["color", "depth", "normal", "instance"],
                "ambient_rgb": [0.1, 0.1, 0.1], "sky_rgb": [0.5, 0.6, 0.7],
                "lens": {"model": "brown_conrady", "hfov_deg": 70, "k1": -0.1, "k2": 0.01, "k3": 0, "k4": 0, "p1": 0, "p2": 0},
                "lights": [{"type": "directional", "direction": [0, 0, -1], "irradiance_rgb": [2, 2, 2]},
                           {"type": "point", "position_m": [0, 0, 10], "intensity_rgb": [50, 50, 50]}]},
     "filters": [{"type": "box_downsample", "factor": 1, "channel": "color"},
                 {"type": "resize", "width_px": 32, "height_px": 16, "channel": "color"},
                 {"type": "gaussian_noise", "sigma": 0.01, "channel": "color", "stage": 1},
                 {"type": "pixel_noise", "sigma1": 0.01, "sigma2": 0.001, "channel": "color", "stage": 2},
                 {"type": "gamma", "gamma": 2.2, "channel": "color"},
                 {"type": "srgb", "channel": "color"},
                 {"type": "grayscale", "channel": "color"},
                 {"type": "jpeg", "quality": 80, "channel": "color"},
                 {"type": "to_rgba8", "channel": "color", "output": "rgba8"}]},
    {"name": "depth", "type": "depth_camera", "mount": {"body": "car"},
     "params": {"width_px": 32, "height_px": 16, "hfov_deg": 80, "max_range_m": 100,
                "lens": {"model": "pinhole", "calibration_px": {"fx": 20, "fy": 20, "cx": 15.5, "cy": 7.5}}}},
    {"name": "gps", "type": "gps", "mount": {"body": "car"},
     "params": {"latitude_deg": 43, "longitude_deg": -89.4, "altitude_m": 260, "enu_from_world_rpy_deg": [0, 0, 0]},
     "noise": {"white_stddev": [1, 1, 2], "random_walk_stddev": [0, 0, 0], "random_walk_time_s": 0,
               "markov_stddev": [1, 1, 1], "markov_time_s": 30, "bias": [0, 0, 0]}},
    {"name": "imu", "type": "imu", "mount": {"body": "car"},
     "noise": {"accel_mps2": {"white_stddev": [0.01, 0.01, 0.01], "scale_error": [0, 0, 0], "range": 160},
               "gyro_radps": {"white_stddev": [0.001, 0.001, 0.001]}}},
    {"name": "mag", "type": "magnetometer", "mount": {"body": "car"},
     "params": {"field_ned_T": [2e-5, 0, 4e-5], "enu_from_world_rpy_deg": [0, 0, 0], "model": "", "latitude_deg": 43,
                "longitude_deg": -89.4, "altitude_m": 260, "year": 2027},
     "noise": {"white_stddev": [1e-7, 1e-7, 1e-7], "scale_error": [0, 0, 0], "range": 1e-3}},
    {"name": "radar", "type": "radar", "mount": {"body": "car", "xyz_m": [2, 0, 0.5]},
     "params": {"frequency_ghz": 77, "bandwidth_mhz": 300, "chirp_time_us": 40, "chirps": 64, "hfov_deg": 60,
                "vfov_deg": 10, "azimuth_resolution_deg": 4, "rays_per_bin": 4, "elevation_rays": 8, "min_range_m": 1,
                "max_range_m": 80, "beamwidth_azimuth_deg": 50, "beamwidth_elevation_deg": 12,
                "reference_rcs_dbsm": 10, "reference_range_m": 80, "snr_threshold_db": 10, "max_detections": 4,
                "raw_returns": true},
     "noise": {"range_m": 0.1, "azimuth_deg": 0.2, "elevation_deg": 0.5, "velocity_mps": 0.05, "rcs_db": 1},
     "filters": [{"type": "radar_clusters", "eps_m": 2.5, "min_points": 2, "velocity_weight_s": 0.5}]}
  ]},
  "run": {"duration_s": 1, "step_s": 0.01, "seed": 7, "devices": 0, "out": "out", "formats": ["files", "mcap"],
          "mcap_compression": "zstd", "mcap_images": "png"}
})";

const char* kBoxObj = "v 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nf 1 2 3\nf 1 3 4\n";
const char* kPosesCsv = "t,x,y,z,roll_deg,pitch_deg,yaw_deg\n0,0,0,0,0,0,0\n1,1,0,0,0,0,90\n";

fs::path all_keys_scenario(const TempDir& dir) {
  write_text(dir / "box.obj", kBoxObj);
  write_text(dir / "poses.csv", kPosesCsv);
  write_text(dir / "all.json", kAllKeys);
  return dir / "all.json";
}

// A scenario around `rig_json` (the sensors' array) with one car.
std::string small_scenario(const std::string& sensors) {
  return R"({"sensorcl": 1, "scene": {"objects": [{"box": {"size_m": [1, 20, 5]}, "pose": {"xyz_m": [10, 0, 0]}}]},
    "bodies": [{"name": "car", "type": "vehicle"}], "rig": {"sensors": )" + sensors + "}}";
}

// The error loading `text` as a scenario gives (empty if none).
std::string load_error(const TempDir& dir, const std::string& text, const std::string& name = "bad.json") {
  write_text(dir / name, text);
  try {
    load_scenario(dir / name);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

std::map<std::string, std::set<std::string>> schema_keys() {
  const scenario::Json schema = scenario::read_json_file((kRoot / "schema/sensorcl-1.schema.json").string());
  std::map<std::string, std::set<std::string>> keys;
  for (const auto& def : schema.at("$defs").items()) {
    std::set<std::string>& k = keys[def.key()];
    for (const auto& p : def.value().at("properties").items()) k.insert(p.key());
  }
  return keys;
}

}  // namespace

TEST_CASE("scenario: the parser reads exactly the schema's keys, kind by kind, both ways") {
  TempDir dir;
  const auto scenario = load_scenario(all_keys_scenario(dir));
  REQUIRE(scenario->sensors.size() == 7);
  // A rig file and a shipped rig reach the rig_file kind.
  validate_file(kRoot / "rigs/reference.json");
  const auto asked = scenario::asked_keys();
  const auto schema = schema_keys();
  // (no structured bindings in CAPTURE: clang before 16 cannot capture them)
  for (const auto& entry : asked) {
    const std::string& kind = entry.first;
    const auto& keys = entry.second;
    CAPTURE(kind);
    REQUIRE(schema.count(kind) == 1);  // every kind the parser reads has a definition
    for (const std::string& k : keys) {
      CAPTURE(k);
      CHECK(schema.at(kind).count(k) == 1);  // every key it asks for is documented
    }
  }
  for (const auto& entry : schema) {
    const std::string& kind = entry.first;
    const auto& keys = entry.second;
    CAPTURE(kind);
    if (keys.empty()) continue;  // objects without keys (imu_params) are never asked anything
    REQUIRE(asked.count(kind) == 1);  // every definition is read
    for (const std::string& k : keys) {
      CAPTURE(k);
      CHECK(asked.at(kind).count(k) == 1);  // every documented key is read
    }
  }
}

TEST_CASE("scenario: values reach the C++ structs, and absent keys keep the C++ defaults") {
  TempDir dir;
  const auto s = load_scenario(all_keys_scenario(dir));
  const auto& lidar = dynamic_cast<const Lidar&>(*s->sensors[0].sensor);
  CHECK(lidar.params().columns == 90);
  CHECK(lidar.params().return_mode == ReturnMode::Dual);
  CHECK(lidar.params().scan_direction == ScanDirection::Anticlockwise);
  CHECK(lidar.params().h_divergence == doctest::Approx(3e-3));
  CHECK(lidar.params().pulse_width == doctest::Approx(10e-9));
  CHECK(s->scene.atmosphere().fog_visibility == 500);
  CHECK(s->scene.atmosphere().rain_rate == 2);
  CHECK(lidar.params().noise.azimuth == doctest::Approx(0.01 * M_PI / 180));
  CHECK(lidar.frame_id() == "lidar_link");
  CHECK(lidar.timing().lag == doctest::Approx(0.01));
  const auto& radar = dynamic_cast<const Radar&>(*s->sensors[6].sensor);
  CHECK(radar.params().bandwidth == doctest::Approx(300e6));
  CHECK(radar.params().chirp_time == doctest::Approx(40e-6));
  CHECK(radar.params().chirps == 64);
  CHECK(radar.params().azimuth_bins() == 15);
  CHECK(radar.params().noise.elevation == doctest::Approx(0.5 * M_PI / 180));
  CHECK(radar.params().raw_returns);
  CHECK(radar.timing().window == doctest::Approx(64 * 40e-6));  // none given: the chirp sequence
  const auto& gps = dynamic_cast<const Gps&>(*s->sensors[3].sensor);
  CHECK(gps.params().latitude == 43);
  CHECK(gps.params().noise.markov_time == 30);
  CHECK(s->run.seed == 7);
  const auto& cam = dynamic_cast<const Camera&>(*s->sensors[1].sensor);
  CHECK(cam.params().channels == (kCameraColor | kCameraDepth | kCameraNormal | kCameraInstance));
  CHECK(s->run.mcap_compression == McapCompression::Zstd);
  CHECK(s->run.mcap_images == ros2::ImageFormat::Png);
  CHECK(s->bodies.size() == 5);
  CHECK(s->attachments.size() == 1);
  CHECK(s->attachments[0].body == s->body("walker").id);

  // Defaults: a lidar, camera and IMU with no params equal their default structs.
  const std::string defaults = small_scenario(R"([
    {"name": "l", "type": "lidar", "mount": {"body": "car"}},
    {"name": "c", "type": "camera", "mount": {"body": "car"}},
    {"name": "i", "type": "imu", "mount": {"body": "car"}}])");
  write_text(dir / "defaults.json", defaults);
  const auto d = load_scenario(dir / "defaults.json");
  const LidarParams lp = dynamic_cast<const Lidar&>(*d->sensors[0].sensor).params(), ld{};
  CHECK(lp.columns == ld.columns);
  CHECK(lp.channels == ld.channels);
  CHECK(lp.hfov == ld.hfov);
  CHECK(lp.max_range == ld.max_range);
  CHECK(lp.h_divergence == doctest::Approx(ld.h_divergence));
  CHECK(lp.return_mode == ld.return_mode);
  const CameraParams cp = dynamic_cast<const Camera&>(*d->sensors[1].sensor).params(), cd{};
  CHECK(cp.width == cd.width);
  CHECK(cp.lens.hfov == doctest::Approx(cd.lens.hfov));
  CHECK(cp.sky == cd.sky);
  CHECK(cp.channels == kCameraAllChannels);
  CHECK(d->sensors[0].sensor->timing().rate == SensorTiming{}.rate);
  CHECK(d->run.duration_s == ScenarioRunSettings{}.duration_s);
}

TEST_CASE("scenario: the HDL-32E and VLP-16 presets equal hdl32e() and vlp16()") {
  TempDir dir;
  write_text(dir / "p.json", small_scenario(R"([
    {"name": "a", "preset": "HDL-32E", "mount": {"body": "car"}},
    {"name": "b", "preset": "VLP-16", "mount": {"body": "car"}}])"));
  const auto s = load_scenario(dir / "p.json");
  for (const auto& entry : {std::pair{0, hdl32e()}, {1, vlp16()}}) {
    const int i = entry.first;
    const LidarParams& expected = entry.second;
    CAPTURE(i);
    const LidarParams p = dynamic_cast<const Lidar&>(*s->sensors[i].sensor).params();
    CHECK(p.columns == expected.columns);
    CHECK(p.channels == expected.channels);
    REQUIRE(p.elevations.size() == expected.elevations.size());
    for (size_t j = 0; j < p.elevations.size(); ++j) CHECK(p.elevations[j] == doctest::Approx(expected.elevations[j]).epsilon(1e-12));
    CHECK(p.vfov_min == doctest::Approx(expected.vfov_min));
    CHECK(p.min_range == expected.min_range);
    CHECK(p.max_range == expected.max_range);
    CHECK(p.h_divergence == doctest::Approx(expected.h_divergence));
    CHECK(p.v_divergence == doctest::Approx(expected.v_divergence));
    CHECK(p.noise.range == expected.noise.range);
    CHECK(p.scan_direction == expected.scan_direction);
    CHECK(s->sensors[i].sensor->timing().rate == kVelodyneRate);
    CHECK(s->sensors[i].sensor->timing().window == doctest::Approx(1.0 / kVelodyneRate));
  }
  // The entry's keys win over the preset's, key by key.
  write_text(dir / "q.json", small_scenario(R"([{"name": "a", "preset": "VLP-16", "mount": {"body": "car"},
    "params": {"columns": 900}, "timing": {"rate_hz": 20, "window_s": 0.05}}])"));
  const auto q = load_scenario(dir / "q.json");
  const LidarParams p = dynamic_cast<const Lidar&>(*q->sensors[0].sensor).params();
  CHECK(p.columns == 900);
  CHECK(p.channels == 16);
  CHECK(q->sensors[0].sensor->timing().rate == 20);
}

TEST_CASE("scenario: every file under scenarios/ and rigs/ validates, and every preset builds") {
  size_t files = 0;
  for (const char* dir : {"scenarios", "rigs"})
    for (const auto& e : fs::recursive_directory_iterator(kRoot / dir))
      if (e.path().extension() == ".json") {
        CAPTURE(e.path());
        CHECK_NOTHROW(validate_file(e.path()));
        ++files;
      }
  CHECK(files >= 9);  // quickstart, the reference rig and Table 1.1's seven
  TempDir dir;
  for (const std::string& name : preset_names()) {
    CAPTURE(name);
    const scenario::Json preset = scenario::parse_json(preset_json(name), name);
    CHECK(preset.contains("type"));
    write_text(dir / "p.json", small_scenario(R"([{"name": "s", "preset": ")" + name + R"(", "mount": {"body": "car"}}])"));
    CHECK_NOTHROW(load_scenario(dir / "p.json"));
  }
}

TEST_CASE("scenario: bad files fail with the file, the JSON path and the reason") {
  TempDir dir;
  const std::string sensor = R"({"name": "l", "type": "lidar", "mount": {"body": "car"}})";
  write_text(dir / "broken.obj", "f 1 2 3\n");  // a face without vertices
  struct Case {
    const char* what;
    std::string text, where, reason;
  };
  const Case cases[] = {
      {"malformed JSON names the line", "{\"sensorcl\": 1,\n  \"rig\": {\"sensors\": [}\n}", "bad.json:2:", "malformed JSON"},
      // nlohmann throws out_of_range, not parse_error, for this (the fuzzer's find).
      {"a number beyond double names the line", "{\"sensorcl\": 1,\n\n  \"x\": 4e99999}", "bad.json:3:8", "number overflow"},
      {"unknown key", small_scenario("[{\"name\": \"l\", \"type\": \"lidar\", \"mount\": {\"body\": \"car\"}, \"params\": {\"colums\": 3}}]"),
       "bad.json: /rig/sensors/0/params/colums", "unknown key \"colums\""},
      {"wrong type", small_scenario("[{\"name\": \"l\", \"type\": \"lidar\", \"mount\": {\"body\": \"car\"}, \"params\": {\"columns\": \"many\"}}]"),
       "bad.json: /rig/sensors/0/params/columns", "expected a non-negative integer, found string"},
      {"negative rate", small_scenario("[{\"name\": \"l\", \"type\": \"lidar\", \"mount\": {\"body\": \"car\"}, \"timing\": {\"rate_hz\": -10}}]"),
       "bad.json: /rig/sensors/0/timing/rate_hz", "must be > 0 (got -10)"},
      {"a size beyond float", R"({"sensorcl": 1, "scene": {"objects": [{"box": {"size_m": [1, 2, 4e50]}}]}, "rig": {"sensors": []}})",
       "bad.json: /scene/objects/0/box/size_m/2", "within +-3.4e+38 (a float's range)"},
      {"a bad number in an array", R"({"sensorcl": 1, "scene": {"objects": [{"box": {"size_m": [1, "2", 3]}}]}, "rig": {"sensors": []}})",
       "bad.json: /scene/objects/0/box/size_m/1", "expected a number, found string"},
      {"a malformed mesh file names its object", R"({"sensorcl": 1, "scene": {"objects": [{"mesh": {"file": "broken.obj"}}]}, "rig": {"sensors": []}})",
       "bad.json: /scene/objects/0", "broken.obj: line 1: face refers to vertex 3"},
      {"missing mesh", R"({"sensorcl": 1, "scene": {"objects": [{"mesh": {"file": "nope.obj"}}]}, "rig": {"sensors": []}})",
       "bad.json: /scene/objects/0/mesh/file", "file not found"},
      {"an unknown camera channel", small_scenario("[{\"name\": \"c\", \"type\": \"camera\", \"mount\": {\"body\": \"car\"}, \"params\": {\"channels\": [\"color\", \"albedo\"]}}]"),
       "bad.json: /rig/sensors/0/params/channels", "unknown channel \"albedo\""},
      {"a camera channel named twice", small_scenario("[{\"name\": \"c\", \"type\": \"camera\", \"mount\": {\"body\": \"car\"}, \"params\": {\"channels\": [\"depth\", \"depth\"]}}]"),
       "bad.json: /rig/sensors/0/params/channels", "named twice"},
      {"unknown body", small_scenario("[{\"name\": \"l\", \"type\": \"lidar\", \"mount\": {\"body\": \"truck\"}}]"),
       "bad.json: /rig/sensors/0/mount/body", "no body named \"truck\""},
      {"unknown preset", small_scenario("[{\"name\": \"l\", \"preset\": \"HDL-99\", \"mount\": {\"body\": \"car\"}}]"),
       "bad.json: /rig/sensors/0/preset", "unknown preset \"HDL-99\""},
      {"no version", R"({"rig": {"sensors": []}})", "bad.json: /sensorcl", "\"sensorcl\": 1"},
      {"window longer than the period",
       small_scenario("[{\"name\": \"l\", \"type\": \"lidar\", \"mount\": {\"body\": \"car\"}, \"timing\": {\"rate_hz\": 10, \"window_s\": 0.5}}]"),
       "bad.json: /rig/sensors/0", "window"},
      {"missing rig file", R"({"sensorcl": 1, "rig": "rigs/none.json"})", "bad.json: /rig", "rig file not found"},
      {"unknown filter", small_scenario("[{\"name\": \"c\", \"type\": \"camera\", \"mount\": {\"body\": \"car\"}, \"filters\": [{\"type\": \"blur\"}]}]"),
       "bad.json: /rig/sensors/0/filters/0/type", "unknown filter type \"blur\""},
      {"radar filter on a camera", small_scenario("[{\"name\": \"c\", \"type\": \"camera\", \"mount\": {\"body\": \"car\"}, \"filters\": [{\"type\": \"radar_clusters\"}]}]"),
       "bad.json: /rig/sensors/0/filters/0/type", "a \"radar_clusters\" filter is for radar sensors, not image ones"},
      {"image filter on a radar", small_scenario("[{\"name\": \"r\", \"type\": \"radar\", \"mount\": {\"body\": \"car\"}, \"filters\": [{\"type\": \"jpeg\"}]}]"),
       "bad.json: /rig/sensors/0/filters/0/type", "a \"jpeg\" filter is for image sensors, not radar ones"},
      {"filter on a lidar", small_scenario("[{\"name\": \"l\", \"type\": \"lidar\", \"mount\": {\"body\": \"car\"}, \"filters\": [{\"type\": \"jpeg\"}]}]"),
       "bad.json: /rig/sensors/0/filters", "a lidar takes no filters"},
      {"bad eps", small_scenario("[{\"name\": \"r\", \"type\": \"radar\", \"mount\": {\"body\": \"car\"}, \"filters\": [{\"type\": \"radar_clusters\", \"eps_m\": 0}]}]"),
       "bad.json: /rig/sensors/0/filters/0/eps_m", ""},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    const std::string error = load_error(dir, c.text);
    CAPTURE(error);
    CHECK(error.find((dir / c.where).string()) != std::string::npos);
    CHECK(error.find(c.reason) != std::string::npos);
  }
  (void)sensor;
}

TEST_CASE("scenario: rpy_deg turns about fixed x, y, z as ROS does, and a Y-up mesh stands up") {
  TempDir dir;
  write_text(dir / "tall.obj", "v 0 0 0\nv 1 0 0\nv 0 2 0\nf 1 2 3\n");  // 2 m along +y: up in a Y-up file
  write_text(dir / "p.json", R"({"sensorcl": 1, "scene": {"objects": [{"mesh": {"file": "tall.obj", "up_axis": "y"}}]},
    "bodies": [{"name": "car", "type": "fixed", "pose": {"xyz_m": [1, 2, 3], "rpy_deg": [0, 0, 90]}},
               {"name": "tilted", "type": "fixed", "pose": {"xyz_m": [0, 0, 0], "rpy_deg": [90, 0, 90]}}],
    "rig": {"sensors": []}})");
  const auto s = load_scenario(dir / "p.json");
  const Pose car = s->world.state(s->body("car").id).pose;
  CHECK((car.orientation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm() < 1e-12);
  CHECK((car.position - Eigen::Vector3d(1, 2, 3)).norm() < 1e-12);
  // R = Rz(90) Rx(90): y -> z (roll) then z stays z: body y ends up along world z.
  const Pose tilted = s->world.state(s->body("tilted").id).pose;
  CHECK((tilted.orientation * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
  // The axis turn is the instance's (import_asset keeps rigid node transforms there).
  const Instance& standing = s->scene.instance(0);
  const Eigen::Vector3f top = standing.object_to_world * s->scene.mesh(standing.mesh).positions[2];
  CHECK((top - Eigen::Vector3f(0, 0, 2)).norm() < 1e-6f);
}

TEST_CASE("scenario: a path-following vehicle passes every waypoint of its path") {
  TempDir dir;
  write_text(dir / "p.json", R"({"sensorcl": 1,
    "bodies": [{"name": "bot", "type": "vehicle", "pose": {"xyz_m": [0, 0, 0]},
                "path": {"waypoints_m": [[20, 0], [40, 20], [40, 50]], "speed_mps": 5, "lookahead_m": 4}}],
    "rig": {"sensors": []}})");
  auto s = load_scenario(dir / "p.json");
  std::vector<double> closest(3, 1e9);
  const std::vector<Eigen::Vector2d> w = {{20, 0}, {40, 20}, {40, 50}};
  for (int i = 0; i < 3000; ++i) {
    s->step(0.01);
    const Eigen::Vector2d p = s->world.state(s->body("bot").id).pose.position.head<2>();
    for (size_t k = 0; k < w.size(); ++k) closest[k] = std::min(closest[k], (p - w[k]).norm());
  }
  for (double d : closest) CHECK(d < 4.5);  // within the lookahead of each
  // It stops at the end of an open path.
  CHECK(s->world.state(s->body("bot").id).linear_velocity.norm() < 1e-9);
}

TEST_CASE("scenario: sensorcl validate, presets and run exit 2 with one line naming the problem") {
  TempDir dir;
  const std::string cli = test::quote(test::tool("sensorcl"));
  auto r = test::run_process(dir, cli + " --help");
  CHECK(r.code == 0);
  CHECK(r.out.find("validate") != std::string::npos);
  r = test::run_process(dir, cli + " presets");
  CHECK(r.code == 0);
  CHECK(r.out.find("OS1-128") != std::string::npos);
  r = test::run_process(dir, cli + " presets VLP-16");
  CHECK(r.code == 0);
  CHECK(scenario::parse_json(r.out, "presets").at("params").at("channels") == 16);
  r = test::run_process(dir, cli + " validate " + test::quote(kRoot / "scenarios/quickstart.json"));
  CHECK(r.code == 0);
  write_text(dir / "neg.json", small_scenario("[{\"name\": \"l\", \"type\": \"lidar\", \"mount\": {\"body\": \"car\"}, \"timing\": {\"rate_hz\": -1}}]"));
  for (const std::string& args : {std::string("validate neg.json"), std::string("run neg.json --out o"),
                                  std::string("run missing.json"), std::string("run"), std::string("bogus"),
                                  std::string("run neg.json --seed -1"), std::string("presets NOPE")}) {
    CAPTURE(args);
    r = test::run_process(dir, cli + " " + args);
    CHECK(r.code == 2);
    CHECK(test::lines_of(r.err).size() == 1);
    CHECK(r.err.rfind("sensorcl: ", 0) == 0);
  }
  r = test::run_process(dir, cli + " validate neg.json");
  CHECK(r.err.find("/rig/sensors/0/timing/rate_hz") != std::string::npos);
}

namespace {

// Every regular file under `dir`, relative path -> bytes.
std::map<std::string, std::string> files_under(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "plan.txt")  // plan.txt names the devices
      files[fs::relative(e.path(), dir).string()] = test::slurp(e.path());
  return files;
}

}  // namespace

TEST_CASE("scenario: sensorcl run stopped by SIGTERM ends at a step with complete files, those of a run that long") {
  TempDir dir;
  write_text(dir / "s.json", small_scenario(R"([
    {"name": "lidar", "type": "lidar", "mount": {"body": "car"}, "timing": {"rate_hz": 10},
     "params": {"columns": 90, "channels": 4}},
    {"name": "gps", "type": "gps", "mount": {"body": "car"}, "timing": {"rate_hz": 10}}])"));
  const std::string cli = test::quote(test::tool("sensorcl"));
  // A run far longer than the test, stopped once its fourth scan is on disk.
  const auto r = test::run_process(
      dir, "(" + cli + " run s.json --seconds 1000000 --out long --format mcap,files --no-progress & pid=$!; i=0; "
                 "while [ ! -s long/lidar/000003.pcd ] && [ $i -lt 1200 ]; do sleep 0.05; i=$((i+1)); done; "
                 "kill -TERM $pid; wait $pid; echo \"exit $?\" >&2)");
  CAPTURE(r.err);
  REQUIRE(r.err.find("exit 143") != std::string::npos);  // 128 + SIGTERM
  CHECK(r.err.find("sensorcl: stopped by signal 15 at ") == 0);
  const std::string marker = "stopped early, at ";
  const size_t at = r.out.find(marker);
  REQUIRE(at != std::string::npos);
  const std::string reached = r.out.substr(at + marker.size(), r.out.find(' ', at + marker.size()) - at - marker.size());
  CAPTURE(reached);
  CHECK(std::stod(reached) >= 0.3);
  // The MCAP has its summary and footer (the test reader checks every CRC).
  const mcap_test::File mcap = mcap_test::read(dir / "long/run.mcap");
  CHECK(!mcap.messages.empty());
  // Everything is what a run of exactly that length writes.
  const auto same = test::run_process(dir, cli + " run s.json --seconds " + reached +
                                               " --out short --format mcap,files --no-progress");
  REQUIRE(same.code == 0);
  CHECK(same.out.find(marker) == std::string::npos);
  const auto stopped_files = files_under(dir / "long"), full_files = files_under(dir / "short");
  CHECK(stopped_files.size() == full_files.size());
  for (const auto& entry : full_files) {
    const std::string& name = entry.first;  // not a structured binding: Clang 14's CAPTURE
    CAPTURE(name);
    REQUIRE(stopped_files.count(name) == 1);
    CHECK(stopped_files.at(name) == entry.second);
  }
}

TEST_SUITE("multi-device") {
  TEST_CASE("scenario: the same scenario and seed give byte-identical MCAP and files on 1 and 3 devices") {
    TempDir dir;
    const fs::path file = all_keys_scenario(dir);
    std::map<std::string, std::string> outputs[2];
    std::map<std::string, uint64_t> messages[2];
    for (int run = 0; run < 2; ++run) {
      auto s = load_scenario(file);
      ScenarioRunOptions options;
      options.devices = run == 0 ? 1u : 3u;
      options.seconds = 0.5;
      options.out = dir / ("out" + std::to_string(run));
      const ScenarioRunSummary summary = run_scenario(*s, options);
      CHECK(summary.devices.size() == *options.devices);
      outputs[run] = files_under(*options.out);
      messages[run] = summary.mcap_messages;
    }
    REQUIRE(outputs[0].count("run.mcap") == 1);
    CHECK(outputs[0].size() == outputs[1].size());
    for (const auto& entry : outputs[0]) {
      const std::string& name = entry.first;
      const auto& bytes = entry.second;
      CAPTURE(name);
      REQUIRE(outputs[1].count(name) == 1);
      CHECK(bytes == outputs[1].at(name));
    }
    CHECK(messages[0] == messages[1]);
    CHECK(messages[0].at("/lidar") == 4);  // frames k with k / 10 + 0.1 (window) + 0.01 (lag) <= 0.5
  }
}

TEST_CASE("scenario: ScenarioRun step by step gives run_scenario's bytes, its frames shared, not copied") {
  TempDir dir;
  const fs::path file = all_keys_scenario(dir);
  ScenarioRunOptions options;
  options.devices = 1u;
  options.seconds = 0.3;
  options.out = dir / "whole";
  auto whole = load_scenario(file);
  const ScenarioRunSummary expected = run_scenario(*whole, options);

  auto stepped = load_scenario(file);
  options.out = dir / "stepped";
  std::vector<std::shared_ptr<const Frame>> frames;
  options.on_shared_frame = [&](const std::shared_ptr<const Frame>& f) { frames.push_back(f); };
  ScenarioRun run(*stepped, options);
  CHECK(run.duration() == doctest::Approx(0.3));
  size_t steps = 0;
  while (!run.done()) {
    run.step();
    ++steps;
    // The frame handed out is the one the access point keeps: shared, not copied.
    if (!frames.empty()) {
      const ScenarioSensor* s = nullptr;
      for (const ScenarioSensor& x : stepped->sensors)
        if (x.sensor->name() == frames.back()->sensor_name) s = &x;
      REQUIRE(s);
      CHECK(s->sensor->output().newest_shared().get() == frames.back().get());
    }
  }
  CHECK(steps == 30);
  CHECK_THROWS_AS(run.step(), Error);
  const ScenarioRunSummary summary = run.finish();
  CHECK_THROWS_AS(run.finish(), Error);
  CHECK(summary.simulated_s == doctest::Approx(expected.simulated_s));
  CHECK(summary.mcap_messages == expected.mcap_messages);
  const auto a = files_under(dir / "whole"), b = files_under(dir / "stepped");
  CHECK(a.size() == b.size());
  for (const auto& entry : a) {
    const std::string& name = entry.first;
    CAPTURE(name);
    REQUIRE(b.count(name) == 1);
    CHECK(entry.second == b.at(name));
  }
  uint64_t delivered = 0;
  for (const SensorRunSummary& r : summary.sensors) delivered += r.frames;
  CHECK(frames.size() == delivered);
}

TEST_CASE("scenario: sensor_from_json builds one rig entry on the given body, errors naming the key") {
  const ScenarioSensor s = sensor_from_json(
      R"({"name": "top", "preset": "VLP-16", "mount": {"body": "any", "xyz_m": [0, 0, 2]},
          "timing": {"lag_s": 0.02}, "params": {"columns": 900}})", 5, "py");
  CHECK(s.type == "lidar");
  CHECK(s.sensor->mount().body == 5);
  CHECK(s.sensor->mount().pose.position.z() == 2.0);
  CHECK(s.sensor->timing().lag == 0.02);
  CHECK(dynamic_cast<const Lidar&>(*s.sensor).params().columns == 900);
  CHECK(dynamic_cast<const Lidar&>(*s.sensor).params().channels == 16);  // the preset's
  try {
    sensor_from_json(R"({"name": "top", "type": "lidar", "mount": {"body": "b"}, "params": {"colums": 9}})", 0, "py");
    FAIL("an unknown key must throw");
  } catch (const Error& e) {
    CHECK(e.where() == "py: /params/colums");
  }
  CHECK_THROWS_AS(sensor_from_json("{\"name\": ", 0, "py"), Error);
  CHECK_THROWS_AS(filter_from_json(R"({"type": "gamma", "gamma": -1})", "py"), Error);
  CHECK(filter_from_json(R"({"type": "srgb"})", "py") != nullptr);
}

TEST_CASE("scenario: the README's example scenario loads as printed") {
  const std::string readme = test::slurp(kRoot / "README.md");
  const size_t start = readme.find("```json\n");
  REQUIRE(start != std::string::npos);
  const size_t end = readme.find("```", start + 8);
  TempDir dir;
  fs::create_directories(dir / "scenarios");
  fs::create_directories(dir / "rigs");
  fs::copy_file(kRoot / "rigs/reference.json", dir / "rigs/reference.json");
  write_text(dir / "scenarios/readme.json", readme.substr(start + 8, end - start - 8));
  const auto s = load_scenario(dir / "scenarios/readme.json");
  CHECK(s->sensors.size() == 4);
  CHECK(s->body("car").path != nullptr);
}
