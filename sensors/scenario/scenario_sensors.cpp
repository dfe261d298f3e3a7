// Sensor entries of a rig: one reader per sensor type, registered in
// kSensorTypes below (the one place a new sensor type is added), plus the
// camera filters. Defaults are the C++ structs'; a preset's JSON is merged
// under the entry's own keys first (schema/sensorcl-1.schema.json, $defs/sensor).
#include <cmath>
#include <iterator>

#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/magnetometer.hpp"
#include "sensorcl/kernels/radar_types.h"
#include "sensorcl/sensors/radar.hpp"
#include "sensorcl/sensors/radar_clusters.hpp"
#include "sensorcl/sensors/scenario/scenario_readers.hpp"

namespace sensorcl::scenario {

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr uint32_t kMaxSide = 32768;

// The parts of an entry a type reader sees: its params and noise objects
// (absent ones read as empty objects of their kind) and the built sensor's
// common arguments.
struct EntryParts {
  std::string name;
  Mount mount;
  SensorTiming timing;
  JsonObject params;
  JsonObject noise;
};

const Json kEmptyObject = Json::object();

JsonObject part(JsonObject& entry, const char* key, const std::string& kind) {
  if (auto o = entry.object(key, kind)) return *o;
  return JsonObject(kEmptyObject, entry.file(), entry.pointer() + "/" + key, kind);
}

Eigen::Matrix3d read_rotation_rpy(JsonObject& o, const char* key, const Eigen::Matrix3d& fallback) {
  if (!o.has(key)) return fallback;
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  o.read(key, rpy);
  rpy *= kDeg;
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// $defs/noise_process: a 3-axis error process in the measurement's unit.
void read_noise_process(JsonObject& o, NoiseParams& n) {
  o.read("white_stddev", n.noise_stddev, Bounds::non_negative());
  o.read("random_walk_stddev", n.random_walk_stddev, Bounds::non_negative());
  o.read("random_walk_time_s", n.random_walk_time, Bounds::non_negative());
  o.read("markov_stddev", n.markov_stddev, Bounds::non_negative());
  o.read("markov_time_s", n.markov_time, Bounds::non_negative());
  o.read("bias", n.bias);
}

// $defs/axis_noise: a noise process with scale error and saturation.
void read_axis(std::optional<JsonObject> o, AxisParams& axis) {
  if (!o) return;
  read_noise_process(*o, axis.noise);
  o->read("scale_error", axis.scale_error);
  o->read("range", axis.range, Bounds::positive());
  o->finish();
}

void read_lens(JsonObject o, LensConfig& lens) {
  o.read_enum<LensModel>("model", lens.model,
                         {{"pinhole", LensModel::Pinhole},
                          {"fov", LensModel::FovLens},
                          {"brown_conrady", LensModel::BrownConrady},
                          {"equidistant", LensModel::Equidistant}});
  o.read_degrees("hfov_deg", lens.hfov, {0.0, 360.0, true});
  for (auto [key, field] : {std::pair{"k1", &lens.k1}, {"k2", &lens.k2}, {"k3", &lens.k3}, {"k4", &lens.k4},
                            {"p1", &lens.p1}, {"p2", &lens.p2}})
    o.read(key, *field);
  if (auto c = o.object("calibration_px", "calibration")) {
    Calibration k;
    c->read("fx", k.fx, Bounds::positive());
    c->read("fy", k.fy, Bounds::positive());
    c->read("cx", k.cx);
    c->read("cy", k.cy);
    if (k.fx <= 0 || k.fy <= 0) c->fail("fx", "a calibration needs fx and fy");
    c->finish();
    lens.calibration = k;
  }
  o.finish();
}

Light read_light(JsonObject o) {
  std::string type = "directional";
  o.read_enum<std::string>("type", type, {{"directional", "directional"}, {"point", "point"}});
  Light light;
  if (type == "directional") {
    Eigen::Vector3d direction(0, 0, -1), irradiance(1, 1, 1);
    o.read("direction", direction);
    o.read("irradiance_rgb", irradiance, Bounds::non_negative());
    if (direction.norm() == 0) o.fail("direction", "must not be zero");
    light = Light::directional(direction, irradiance);
  } else {
    Eigen::Vector3d position(0, 0, 10), intensity(1, 1, 1);
    o.read("position_m", position);
    o.read("intensity_rgb", intensity, Bounds::non_negative());
    light = Light::point(position, intensity);
  }
  o.finish();
  return light;
}

// --- one reader per sensor type -------------------------------------------------

std::shared_ptr<Sensor> make_lidar(EntryParts& e) {
  LidarParams p;
  JsonObject& o = e.params;
  o.read("columns", p.columns, 1, 1u << 20);
  o.read("channels", p.channels, 1, 4096);
  o.read_degrees("hfov_deg", p.hfov, {0.0, 360.0, true});
  o.read_enum<ScanDirection>("scan_direction", p.scan_direction,
                             {{"clockwise", ScanDirection::Clockwise}, {"anticlockwise", ScanDirection::Anticlockwise}});
  o.read_degrees("vfov_min_deg", p.vfov_min, Bounds::between(-90, 90));
  o.read_degrees("vfov_max_deg", p.vfov_max, Bounds::between(-90, 90));
  std::vector<double> elevations;
  o.read("elevations_deg", elevations, Bounds::between(-90, 90));
  if (o.has("elevations_deg")) {
    p.elevations.clear();
    for (double d : elevations) p.elevations.push_back(d * kDeg);
  }
  o.read("min_range_m", p.min_range, Bounds::non_negative());
  o.read("max_range_m", p.max_range, Bounds::positive());
  o.read_enum<BeamShape>("beam_shape", p.beam_shape,
                         {{"rectangular", BeamShape::Rectangular}, {"elliptical", BeamShape::Elliptical}});
  o.read("sample_radius", p.sample_radius, 1, 64);
  double h_mrad = p.h_divergence * 1e3, v_mrad = p.v_divergence * 1e3;
  o.read("h_divergence_mrad", h_mrad, Bounds::non_negative());
  o.read("v_divergence_mrad", v_mrad, Bounds::non_negative());
  p.h_divergence = h_mrad * 1e-3;
  p.v_divergence = v_mrad * 1e-3;
  o.read("beam_sigma", p.beam_sigma, Bounds::non_negative());
  o.read_enum<ReturnMode>("return_mode", p.return_mode,
                          {{"strongest", ReturnMode::Strongest},
                           {"first", ReturnMode::First},
                           {"last", ReturnMode::Last},
                           {"mean", ReturnMode::Mean},
                           {"dual", ReturnMode::Dual}});
  o.read("range_resolution_m", p.range_resolution, Bounds::positive());
  o.read("intensity_threshold", p.intensity_threshold, Bounds::non_negative());
  o.read("falloff_range_m", p.falloff_range, Bounds::non_negative());
  double pulse_ns = p.pulse_width * 1e9;
  o.read("pulse_width_ns", pulse_ns, Bounds::positive());
  p.pulse_width = pulse_ns * 1e-9;
  o.read("fog_threshold", p.fog_threshold, Bounds::non_negative());
  double beam_mm = p.beam_diameter * 1e3;
  o.read("beam_diameter_mm", beam_mm, Bounds::non_negative());
  p.beam_diameter = beam_mm * 1e-3;
  JsonObject& n = e.noise;
  n.read("range_m", p.noise.range, Bounds::non_negative());
  n.read("intensity", p.noise.intensity, Bounds::non_negative());
  n.read_degrees("azimuth_deg", p.noise.azimuth, Bounds::non_negative());
  n.read_degrees("elevation_deg", p.noise.elevation, Bounds::non_negative());
  return std::make_shared<Lidar>(e.name, e.mount, e.timing, p);
}

// "channels": a non-empty list of the camera's channel names, each once.
uint32_t read_camera_channels(JsonObject& o) {
  std::string known;
  for (const char* name : kCameraChannelNames) known.append(known.empty() ? " (" : ", ").append(name);
  known += ")";
  const Json* list = o.raw("channels");
  if (!list) return kCameraAllChannels;
  if (!list->is_array() || list->empty())
    o.fail("channels", std::string("expected a non-empty list of channels").append(known));
  uint32_t bits = 0;
  for (const Json& v : *list) {
    uint32_t bit = 0;
    for (uint32_t i = 0; i < std::size(kCameraChannelNames); ++i)
      if (v.is_string() && v.get<std::string>() == kCameraChannelNames[i]) bit = 1u << i;
    if (!bit) o.fail("channels", std::string("unknown channel ").append(v.dump()).append(known));
    if (bits & bit) o.fail("channels", std::string("channel ").append(v.dump()).append(" named twice"));
    bits |= bit;
  }
  return bits;
}

std::shared_ptr<Sensor> make_camera(EntryParts& e) {
  CameraParams p;
  JsonObject& o = e.params;
  o.read("width_px", p.width, 1, kMaxSide);
  o.read("height_px", p.height, 1, kMaxSide);
  if (auto lens = o.object("lens", "lens")) read_lens(*lens, p.lens);
  o.read("supersample", p.supersample, 1, kCameraMaxSupersample);
  for (JsonObject l : o.objects("lights", "light")) p.lights.push_back(read_light(l));
  o.read("ambient_rgb", p.ambient, Bounds::non_negative());
  o.read("sky_rgb", p.sky, Bounds::non_negative());
  o.read("max_range_m", p.max_range, Bounds::positive());
  o.read("shadow_eps", p.shadow_eps, Bounds::non_negative());
  p.channels = read_camera_channels(o);
  return std::make_shared<Camera>(e.name, e.mount, e.timing, p);
}

std::shared_ptr<Sensor> make_depth_camera(EntryParts& e) {
  DepthCameraParams p;
  JsonObject& o = e.params;
  o.read("width_px", p.width, 1, kMaxSide);
  o.read("height_px", p.height, 1, kMaxSide);
  o.read_degrees("hfov_deg", p.hfov, {0.0, 180.0, true});
  o.read("max_range_m", p.max_range, Bounds::positive());
  if (auto lens = o.object("lens", "lens")) {
    LensConfig config;
    read_lens(*lens, config);
    p.lens = config;
  }
  return std::make_shared<DepthCamera>(e.name, e.mount, e.timing, p);
}

std::shared_ptr<Sensor> make_gps(EntryParts& e) {
  GpsParams p;
  JsonObject& o = e.params;
  o.read("latitude_deg", p.latitude, Bounds::between(-90, 90));
  o.read("longitude_deg", p.longitude, Bounds::between(-180, 180));
  o.read("altitude_m", p.altitude);
  p.enu_from_world = read_rotation_rpy(o, "enu_from_world_rpy_deg", p.enu_from_world);
  read_noise_process(e.noise, p.noise);
  return std::make_shared<Gps>(e.name, e.mount, e.timing, p);
}

std::shared_ptr<Sensor> make_imu(EntryParts& e) {
  ImuParams p;
  read_axis(e.noise.object("accel_mps2", "axis_noise"), p.accel);
  read_axis(e.noise.object("gyro_radps", "axis_noise"), p.gyro);
  return std::make_shared<Imu>(e.name, e.mount, e.timing, p);
}

std::shared_ptr<Sensor> make_magnetometer(EntryParts& e) {
  MagnetometerParams p;
  JsonObject& o = e.params;
  o.read("field_ned_T", p.field_ned);
  p.enu_from_world = read_rotation_rpy(o, "enu_from_world_rpy_deg", p.enu_from_world);
  o.read("model", p.model);
  o.read("latitude_deg", p.latitude, Bounds::between(-90, 90));
  o.read("longitude_deg", p.longitude, Bounds::between(-180, 180));
  o.read("altitude_m", p.altitude);
  o.read("year", p.year, Bounds::between(1900, 2100));
  read_noise_process(e.noise, p.noise.noise);
  e.noise.read("scale_error", p.noise.scale_error);
  e.noise.read("range", p.noise.range, Bounds::positive());
  return std::make_shared<Magnetometer>(e.name, e.mount, e.timing, p);
}

std::shared_ptr<Sensor> make_radar(EntryParts& e) {
  RadarParams p;
  JsonObject& o = e.params;
  double frequency_ghz = p.frequency * 1e-9, bandwidth_mhz = p.bandwidth * 1e-6, chirp_us = p.chirp_time * 1e6;
  o.read("frequency_ghz", frequency_ghz, Bounds::positive());
  o.read("bandwidth_mhz", bandwidth_mhz, Bounds::positive());
  o.read("chirp_time_us", chirp_us, Bounds::positive());
  p.frequency = frequency_ghz * 1e9, p.bandwidth = bandwidth_mhz * 1e6, p.chirp_time = chirp_us * 1e-6;
  o.read("chirps", p.chirps, 2, 1u << 16);
  o.read_degrees("hfov_deg", p.hfov, {0.0, 360.0, true});
  o.read_degrees("vfov_deg", p.vfov, {0.0, 180.0, true});
  o.read_degrees("azimuth_resolution_deg", p.azimuth_resolution, Bounds::positive());
  o.read("rays_per_bin", p.rays_per_bin, 1, SCL_RADAR_MAX_BIN_RAYS);
  o.read("elevation_rays", p.elevation_rays, 1, SCL_RADAR_MAX_BIN_RAYS);
  o.read("min_range_m", p.min_range, Bounds::non_negative());
  o.read("max_range_m", p.max_range, Bounds::positive());
  o.read_degrees("beamwidth_azimuth_deg", p.beamwidth_azimuth, Bounds::non_negative());
  o.read_degrees("beamwidth_elevation_deg", p.beamwidth_elevation, Bounds::non_negative());
  o.read("reference_rcs_dbsm", p.reference_rcs_dbsm, Bounds::between(-100, 100));
  o.read("reference_range_m", p.reference_range, Bounds::positive());
  o.read("snr_threshold_db", p.snr_threshold_db, Bounds::between(-100, 100));
  o.read("max_detections", p.max_detections, 1, SCL_RADAR_MAX_DETECTIONS);
  o.read("raw_returns", p.raw_returns);
  JsonObject& n = e.noise;
  n.read("range_m", p.noise.range, Bounds::non_negative());
  n.read_degrees("azimuth_deg", p.noise.azimuth, Bounds::non_negative());
  n.read_degrees("elevation_deg", p.noise.elevation, Bounds::non_negative());
  n.read("velocity_mps", p.noise.velocity, Bounds::non_negative());
  n.read("rcs_db", p.noise.rcs_db, Bounds::non_negative());
  return std::make_shared<Radar>(e.name, e.mount, e.timing, p);
}

struct SensorType {
  const char* name;
  std::shared_ptr<Sensor> (*make)(EntryParts&);
  const char* filters;  // the filter family it takes ("image", "radar"), or none
};

// The one registry of sensor types the files know.
const SensorType kSensorTypes[] = {
    {"lidar", make_lidar, nullptr},          {"camera", make_camera, "image"},
    {"depth_camera", make_depth_camera, "image"}, {"gps", make_gps, nullptr},
    {"imu", make_imu, nullptr},              {"magnetometer", make_magnetometer, nullptr},
    {"radar", make_radar, "radar"},
};

const SensorType& sensor_type(JsonObject& entry, const std::string& type) {
  std::string names;
  for (const SensorType& t : kSensorTypes) {
    if (type == t.name) return t;
    names += (names.empty() ? "" : ", ") + std::string(t.name);
  }
  entry.fail("type", "unknown sensor type \"" + type + "\" (one of: " + names + ")");
}

// --- filters ---------------------------------------------------------------------

// `family`: the sensor's filter family ("image", "radar"); null: any.
std::shared_ptr<Filter> read_filter(const Json& value, const std::string& file, const std::string& pointer,
                                    const char* family) {
  if (!value.is_object() || !value.contains("type") || !value["type"].is_string())
    throw Error("a filter is an object with a \"type\"", file + ": " + pointer);
  const std::string type = value["type"].get<std::string>();
  JsonObject o(value, file, pointer, "filter_" + type);
  const std::string filter_family = type == "radar_clusters" ? "radar" : "image";
  if (family && filter_family != family)
    o.fail("type", "a \"" + type + "\" filter is for " + filter_family + " sensors, not " + family + " ones");
  std::string ignored;
  o.read("type", ignored);
  std::string channel = "color";
  uint32_t stage = 0;
  std::shared_ptr<Filter> filter;
  if (type == "box_downsample") {
    uint32_t factor = 2;
    o.read("factor", factor, 1, 64);
    o.read("channel", channel);
    filter = std::make_shared<BoxDownsample>(factor, channel);
  } else if (type == "resize") {
    uint32_t w = 0, h = 0;
    o.read("width_px", w, 1, 65536);
    o.read("height_px", h, 1, 65536);
    o.read("channel", channel);
    if (w == 0 || h == 0) o.fail("width_px", "resize needs width_px and height_px");
    filter = std::make_shared<Resize>(w, h, channel);
  } else if (type == "gaussian_noise") {
    double sigma = 0;
    o.read("sigma", sigma, Bounds::non_negative());
    o.read("channel", channel);
    o.read("stage", stage, 0, 65535);
    filter = std::make_shared<GaussianNoise>(sigma, channel, stage);
  } else if (type == "pixel_noise") {
    double sigma1 = 0, sigma2 = 0;
    o.read("sigma1", sigma1, Bounds::non_negative());
    o.read("sigma2", sigma2, Bounds::non_negative());
    o.read("channel", channel);
    o.read("stage", stage, 0, 65535);
    filter = std::make_shared<PixelDependentNoise>(sigma1, sigma2, channel, stage);
  } else if (type == "gamma") {
    double gamma = 2.2;
    o.read("gamma", gamma, Bounds::positive());
    o.read("channel", channel);
    filter = std::make_shared<Gamma>(gamma, channel);
  } else if (type == "srgb") {
    o.read("channel", channel);
    filter = std::make_shared<SrgbEncode>(channel);
  } else if (type == "grayscale") {
    o.read("channel", channel);
    filter = std::make_shared<Grayscale>(channel);
  } else if (type == "jpeg") {
    int quality = 90;
    o.read("quality", quality, 1, 100);
    o.read("channel", channel);
    filter = std::make_shared<JpegArtifacts>(quality, channel);
  } else if (type == "to_rgba8") {
    std::string output = "rgba8";
    o.read("channel", channel);
    o.read("output", output);
    filter = std::make_shared<ToRgba8>(channel, output);
  } else if (type == "radar_clusters") {
    RadarClusterParams p;
    o.read("eps_m", p.eps, Bounds::positive());
    o.read("min_points", p.min_points, 1, 1u << 20);
    o.read("velocity_weight_s", p.velocity_weight, Bounds::non_negative());
    filter = std::make_shared<RadarClusters>(p);
  } else {
    o.fail("type", "unknown filter type \"" + type +
                       "\" (box_downsample, resize, gaussian_noise, pixel_noise, gamma, srgb, grayscale, jpeg, to_rgba8, "
                       "radar_clusters)");
  }
  o.finish();
  return filter;
}

// The entry with its preset's type, params, noise and timing merged under
// its own (the entry's keys win, key by key).
Json with_preset(const JsonObject& entry, const Json& value) {
  if (!value.contains("preset")) return value;
  if (!value["preset"].is_string()) throw Error("expected a preset name (string)", entry.where("preset"));
  const std::string name = value["preset"].get<std::string>();
  const Json* preset = find_preset(name);
  if (!preset) {
    std::string names;
    for (const std::string& n : preset_names()) names += (names.empty() ? "" : ", ") + n;
    throw Error("unknown preset \"" + name + "\" (sensorcl presets lists them: " + names + ")", entry.where("preset"));
  }
  Json merged = value;
  for (const auto& item : preset->items()) {
    if (!merged.contains(item.key())) {
      merged[item.key()] = item.value();
    } else if (item.value().is_object() && merged[item.key()].is_object()) {
      Json combined = item.value();
      combined.merge_patch(merged[item.key()]);
      merged[item.key()] = combined;
    }
  }
  return merged;
}

}  // namespace

ScenarioSensor read_sensor(JsonObject raw_entry, const BodyLookup& bodies) {
  // The merged entry lives as long as its readers (they hold pointers into it).
  const Json merged = with_preset(raw_entry, raw_entry.json());
  JsonObject entry(merged, raw_entry.file(), raw_entry.pointer(), "sensor");
  std::string preset, name;
  entry.read("preset", preset);
  entry.read("name", name);
  if (name.empty()) entry.fail("name", "a sensor needs a name");
  ScenarioSensor out;
  entry.read("type", out.type);
  if (out.type.empty()) entry.fail("type", "a sensor needs a type (or a preset that gives one)");
  const SensorType& type = sensor_type(entry, out.type);
  // Kinds are per type, so the schema lists each type's keys.
  EntryParts parts{name, {}, {}, part(entry, "params", out.type + "_params"), part(entry, "noise", out.type + "_noise")};
  if (auto m = entry.object("mount", "mount")) {
    m->read("body", out.body);
    if (out.body.empty()) m->fail("body", "a mount names its body");
    parts.mount.body = bodies(out.body, m->where("body"));
    parts.mount.pose = read_pose_fields(*m, {}, false);
    m->finish();
  } else {
    entry.fail("mount", "a sensor needs a mount (its body and pose)");
  }
  if (auto t = entry.object("timing", "timing")) {
    t->read("rate_hz", parts.timing.rate, Bounds::positive());
    t->read("lag_s", parts.timing.lag, Bounds::non_negative());
    t->read("window_s", parts.timing.window, Bounds::non_negative());
    t->read("offset_s", parts.timing.offset);
    t->finish();
  }
  std::string frame_id;
  entry.read("frame_id", frame_id);
  try {
    out.sensor = type.make(parts);
    out.sensor->validate();
  } catch (const Error& e) {
    // Impossible combinations the sensor's own checks find (a lens too wide
    // for its image, a window longer than the period) name the entry too.
    if (e.where().rfind(entry.file() + ": ", 0) == 0) throw;
    throw Error(e.reason() + " (" + e.where() + ")", entry.where());
  }
  parts.params.finish();
  parts.noise.finish();
  if (!frame_id.empty()) out.sensor->set_frame_id(frame_id);
  const Json* filters = entry.raw("filters");
  if (filters) {
    if (!filters->is_array()) entry.fail("filters", "expected an array of filters");
    if (!type.filters && !filters->empty()) entry.fail("filters", "a " + out.type + " takes no filters");
    for (size_t i = 0; i < filters->size(); ++i) {
      const std::string pointer = entry.pointer() + "/filters/" + std::to_string(i);
      try {
        out.sensor->add_filter(read_filter((*filters)[i], entry.file(), pointer, type.filters));
      } catch (const Error& e) {
        if (e.where().rfind(entry.file(), 0) == 0) throw;
        throw Error(e.reason(), entry.file() + ": " + pointer);
      }
    }
  }
  if (auto o = entry.object("outputs", "outputs")) {
    o->read("files", out.files);
    o->read("mcap", out.mcap);
    o->read("preview_every", out.preview_every);
    o->finish();
  }
  entry.finish();
  return out;
}

std::vector<ScenarioSensor> read_rig(const Json& rig, const std::string& file, const std::string& pointer,
                                     const std::filesystem::path& folder, const BodyLookup& bodies) {
  if (rig.is_string()) {
    const std::filesystem::path path = folder / rig.get<std::string>();
    if (!std::filesystem::is_regular_file(path)) throw Error("rig file not found: " + path.string(), file + ": " + pointer);
    const std::string rig_file = path.string();
    const Json text = read_json_file(rig_file);
    JsonObject top(text, rig_file, "", "rig_file");
    int version = 0;
    top.read("sensorcl", version, 1, 1);
    if (version != 1) top.fail("sensorcl", "a rig file starts with \"sensorcl\": 1");
    std::string description;
    top.read("description", description);
    std::vector<ScenarioSensor> sensors;
    for (JsonObject s : top.objects("sensors", "sensor")) sensors.push_back(read_sensor(s, bodies));
    top.finish();
    return sensors;
  }
  JsonObject top(rig, file, pointer, "rig");
  std::string description;
  top.read("description", description);
  std::vector<ScenarioSensor> sensors;
  for (JsonObject s : top.objects("sensors", "sensor")) sensors.push_back(read_sensor(s, bodies));
  top.finish();
  return sensors;
}

}  // namespace sensorcl::scenario

namespace sensorcl {

ScenarioSensor sensor_from_json(const std::string& entry, BodyId body, const std::string& where) {
  const scenario::Json json = scenario::parse_json(entry, where);
  return scenario::read_sensor(scenario::JsonObject(json, where, "", "sensor"),
                               [body](const std::string&, const std::string&) { return body; });
}

std::shared_ptr<Filter> filter_from_json(const std::string& entry, const std::string& where) {
  return scenario::read_filter(scenario::parse_json(entry, where), where, "", nullptr);
}

}  // namespace sensorcl
