// The "scene" and "bodies" parts of a scenario file, and poses
// (sensors/scenario/scenario.hpp has the format; schema/sensorcl-1.schema.json
// every key).
#include <cmath>
#include <fstream>
#include <sstream>

#include <Eigen/Geometry>

#include "sensorcl/scene/asset.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/scenario/scenario_readers.hpp"

namespace sensorcl::scenario {

namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Quaterniond from_rpy(const Eigen::Vector3d& rpy_rad) {
  return Eigen::AngleAxisd(rpy_rad.z(), Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(rpy_rad.y(), Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(rpy_rad.x(), Eigen::Vector3d::UnitX());
}

Eigen::Affine3f to_affine(const Pose& p) {
  Eigen::Affine3d a = Eigen::Translation3d(p.position) * p.orientation;
  return a.cast<float>();
}

std::filesystem::path existing_file(JsonObject& o, std::string_view key, const std::filesystem::path& folder) {
  std::string name;
  o.read(key, name);
  if (name.empty()) o.fail(key, "a file name is required");
  const std::filesystem::path path = folder / name;
  if (!std::filesystem::is_regular_file(path)) o.fail(key, "file not found: " + path.string());
  return path;
}

}  // namespace

Pose read_pose(JsonObject o, const GroundHeight& ground) {
  const Pose pose = read_pose_fields(o, ground, true);
  o.finish();
  return pose;
}

Pose read_pose_fields(JsonObject& o, const GroundHeight& ground, bool allow_ground) {
  Pose pose;
  const bool xyz = o.has("xyz_m");
  const bool xy = allow_ground && o.has("xy_m"), above = allow_ground && o.has("z_above_ground_m");
  if (xyz && (xy || above)) o.fail("xyz_m", "give either xyz_m or xy_m with z_above_ground_m, not both");
  o.read("xyz_m", pose.position);
  if (xy || above) {
    std::vector<double> v;
    o.read("xy_m", v);
    if (v.size() != 2) o.fail("xy_m", "expected 2 numbers (x, y) with z_above_ground_m");
    double h = 0;
    o.read("z_above_ground_m", h);
    if (!above) o.fail("xy_m", "xy_m needs z_above_ground_m");
    if (!ground) o.fail("z_above_ground_m", "needs a reference scene (scene.reference) to stand on");
    pose.position = {v[0], v[1], ground(v[0], v[1]) + h};
  }
  if (o.has("rpy_deg") && o.has("quaternion_wxyz")) o.fail("rpy_deg", "give either rpy_deg or quaternion_wxyz, not both");
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  o.read("rpy_deg", rpy);
  pose.orientation = from_rpy(rpy * kDeg);
  std::vector<double> q;
  o.read("quaternion_wxyz", q);
  if (o.has("quaternion_wxyz")) {
    if (q.size() != 4) o.fail("quaternion_wxyz", "expected 4 numbers (w, x, y, z)");
    Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (!(std::abs(quat.norm() - 1.0) < 1e-3))
      o.fail("quaternion_wxyz", "must be a unit quaternion (norm " + std::to_string(quat.norm()) + ")");
    pose.orientation = quat.normalized();
  }
  return pose;
}

namespace {

Material read_material(JsonObject o) {
  Material m;
  o.read("name", m.name);
  Eigen::Vector3d albedo = m.albedo.cast<double>();
  o.read("albedo", albedo, Bounds::between(0, 1));
  m.albedo = albedo.cast<float>();
  double reflectance = m.lidar_reflectance;
  o.read("lidar_reflectance", reflectance, Bounds::between(0, 1));
  m.lidar_reflectance = static_cast<float>(reflectance);
  double rho = m.radar_reflectivity, exponent = m.radar_exponent;
  o.read("radar_reflectivity", rho, Bounds::non_negative());
  o.read("radar_exponent", exponent, Bounds::non_negative());
  m.radar_reflectivity = static_cast<float>(rho);
  m.radar_exponent = static_cast<float>(exponent);
  o.finish();
  return m;
}

// A shape's mesh ($defs/plane, box, sphere, cylinder, cone).
Mesh read_shape(const std::string& type, JsonObject o) {
  Mesh mesh;
  if (type == "plane") {
    std::vector<double> size;
    int segments = 1;
    o.read("size_m", size, Bounds::positive());
    o.read("segments", segments, 1, 4096);
    if (size.size() != 2) o.fail("size_m", "expected 2 numbers (x, y) > 0");
    mesh = make_plane(float(size[0]), float(size[1]), segments, segments);
  } else if (type == "box") {
    Eigen::Vector3d size = Eigen::Vector3d::Ones();
    o.read("size_m", size, Bounds::positive());
    mesh = make_box((0.5 * size).cast<float>());
  } else if (type == "sphere") {
    double radius = 1;
    int segments = 32, rings = 16;
    o.read("radius_m", radius, Bounds::positive());
    o.read("segments", segments, 3, 4096);
    o.read("rings", rings, 2, 4096);
    mesh = make_uv_sphere(float(radius), segments, rings);
  } else {
    double radius = 0.5, height = 1;
    int segments = 32;
    bool caps = true;
    o.read("radius_m", radius, Bounds::positive());
    o.read("height_m", height, Bounds::positive());
    o.read("segments", segments, 3, 4096);
    if (type == "cylinder") o.read("caps", caps);
    mesh = type == "cylinder" ? make_cylinder(float(radius), float(height), segments, caps)
                              : make_cone(float(radius), float(height), segments);
  }
  o.finish();
  return mesh;
}

// {"name": value, ...} ($defs/mesh_file class_ids, lidar_reflectance): names are free, so
// the map is read here rather than as a JsonObject of fixed keys.
std::vector<std::pair<std::string, double>> read_name_map(JsonObject& o, std::string_view key, double lo, double hi,
                                                          bool integer) {
  std::vector<std::pair<std::string, double>> out;
  const Json* map = o.raw(key);
  if (!map) return out;
  if (!map->is_object()) o.fail(key, "expected an object of names, found " + json_type_name(*map));
  for (const auto& [name, value] : map->items()) {
    const std::string at = o.where(key) + "/" + name;
    if (name.empty()) throw Error("names must not be empty", at);
    if (!value.is_number() || (integer && !value.is_number_integer()))
      throw Error(std::string("expected ") + (integer ? "an integer" : "a number") + ", found " + json_type_name(value), at);
    const double v = value.get<double>();
    if (!(v >= lo && v <= hi)) throw Error("must be in " + std::to_string(lo) + " .. " + std::to_string(hi), at);
    out.emplace_back(name, v);
  }
  return out;
}

const std::vector<std::pair<std::string, Axis>> kAxes = {
    {"auto", Axis::auto_detect}, {"x", Axis::pos_x}, {"-x", Axis::neg_x}, {"y", Axis::pos_y},
    {"-y", Axis::neg_y},         {"z", Axis::pos_z}, {"-z", Axis::neg_z}};

// A model file ($defs/mesh_file) and its import options.
Asset read_mesh_file(JsonObject o, const std::filesystem::path& folder, uint32_t default_class_id) {
  const std::filesystem::path path = existing_file(o, "file", folder);
  ImportOptions options;
  double scale = 1.0;
  o.read("scale", scale, Bounds::positive());
  options.scale = float(scale);
  o.read("file_units", options.file_units);
  o.read_enum("up_axis", options.up, kAxes);
  o.read_enum("forward_axis", options.forward, kAxes);
  o.read("flip_winding", options.flip_winding);
  o.read_enum<ImportOptions::Recentre>("recentre", options.recentre,
                                       {{"none", ImportOptions::Recentre::none},
                                        {"centre", ImportOptions::Recentre::centre},
                                        {"base", ImportOptions::Recentre::base}});
  for (const auto& [name, id] : read_name_map(o, "class_ids", 0, UINT32_MAX, true))
    options.class_ids.emplace_back(name, uint32_t(id));
  for (const auto& [name, r] : read_name_map(o, "lidar_reflectance", 0, 1, false))
    options.lidar_reflectance.emplace_back(name, float(r));
  options.default_class_id = default_class_id;
  if (options.up != Axis::auto_detect && options.forward != Axis::auto_detect) {
    try {
      axis_rotation(options.up, options.forward, "");
    } catch (const Error& e) {
      o.fail("forward_axis", e.reason());
    }
  }
  o.finish();
  return import_asset(path, options);
}

const std::vector<std::string> kShapeTypes = {"plane", "box", "sphere", "cylinder", "cone"};

}  // namespace

GroundHeight read_scene(JsonObject o, Scenario& scenario, const std::filesystem::path& folder,
                        std::map<std::string, std::vector<InstanceId>>& instances_of_body) {
  GroundHeight ground;
  if (auto ref = o.object("reference", "reference_scene")) {
    uint64_t seed = 1;
    ref->read("seed", seed);
    ref->finish();
    auto info = std::make_shared<ReferenceSceneInfo>(build_reference_scene(scenario.scene, seed));
    ground = [info](double x, double y) { return double(info->ground_height(float(x), float(y))); };
  }
  if (auto a = o.object("atmosphere", "atmosphere")) {
    Atmosphere atmosphere;
    a->read("fog_mor_m", atmosphere.fog_visibility, Bounds::non_negative());
    Eigen::Vector3d fog = atmosphere.fog_color.cast<double>();
    a->read("fog_color_rgb", fog, Bounds::non_negative());
    atmosphere.fog_color = fog.cast<float>();
    a->read("rain_mm_per_h", atmosphere.rain_rate, Bounds::between(0, 500));
    a->read("snow_mm_per_h", atmosphere.snow_rate, Bounds::between(0, 100));
    if (atmosphere.rain_rate > 0 && atmosphere.snow_rate > 0)
      a->fail("snow_mm_per_h", "rain and snow at once (sleet) are not modelled: set one of them");
    a->finish();
    scenario.scene.set_atmosphere(atmosphere);
  }
  std::map<std::string, Material> materials;
  for (JsonObject m : o.objects("materials", "material")) {
    const std::string where = m.where("name");
    Material material = read_material(m);
    if (material.name.empty() || materials.count(material.name))
      throw Error("material names must be unique and not empty (\"" + material.name + "\")", where);
    materials[material.name] = material;
  }
  for (JsonObject obj : o.objects("objects", "object")) {
    std::string name = "object", material, body;
    uint32_t class_id = 0, instance_id = 0;
    obj.read("name", name);
    obj.read("material", material);
    obj.read("class_id", class_id);
    obj.read("instance_id", instance_id);
    obj.read("body", body);
    Pose pose;
    if (auto p = obj.object("pose", "pose")) pose = read_pose(*p, ground);
    Asset asset;
    int kinds = 0;
    // The mesh builders' and readers' errors name no JSON path: add the object's.
    const auto at_object = [&obj](auto build) {
      try {
        return build();
      } catch (const Error& e) {
        if (e.where().rfind(obj.file() + ":", 0) == 0) throw;
        throw Error(e.what(), obj.where());
      }
    };
    for (const std::string& type : kShapeTypes)
      if (auto shape = obj.object(type, type)) {
        asset.meshes = {at_object([&] { return read_shape(type, *shape); })};
        asset.mesh_names = {name};
        asset.instances = {AssetInstance{.mesh = 0, .name = name, .class_id = class_id}};
        ++kinds;
      }
    if (auto file = obj.object("mesh", "mesh_file")) {
      asset = at_object([&] { return read_mesh_file(*file, folder, class_id); });
      ++kinds;
    }
    if (kinds != 1) obj.fail("", "an object needs exactly one of plane, box, sphere, cylinder, cone or mesh");
    if (!material.empty()) {
      const auto it = materials.find(material);
      if (it == materials.end()) obj.fail("material", "no material named \"" + material + "\" in scene.materials");
      for (Mesh& mesh : asset.meshes) {
        mesh.materials = {it->second};
        mesh.face_materials.clear();
      }
    }
    obj.finish();
    // One mesh keeps the object's name; the meshes of a model file are "object/mesh".
    if (asset.meshes.size() == 1) asset.mesh_names = {name};
    const std::vector<InstanceId> placed =
        add_asset(scenario.scene, asset, to_affine(pose), instance_id, asset.meshes.size() == 1 ? "" : name + "/");
    if (!body.empty())
      for (size_t i = 0; i < placed.size(); ++i) {
        instances_of_body[body].push_back(placed[i]);
        // Instance transforms are rigid (import_asset bakes the rest into the meshes).
        const Eigen::Affine3d node = asset.instances[i].object_to_asset.cast<double>();
        Pose offset;
        offset.position = pose.position + pose.orientation * node.translation();
        offset.orientation = pose.orientation * Eigen::Quaterniond(node.rotation()).normalized();
        scenario.attachments.push_back({placed[i], 0, offset});  // body resolved once bodies are read
      }
  }
  o.finish();
  return ground;
}

namespace {

// t,x,y,z,roll_deg,pitch_deg,yaw_deg rows (a header line first), times increasing.
Trajectory read_pose_csv(const std::filesystem::path& path, const std::string& where) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open pose CSV " + path.string(), where);
  struct Sample {
    double t;
    Pose pose;
  };
  std::vector<Sample> samples;
  std::string line;
  size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 || line.empty()) continue;  // header
    std::stringstream s(line);
    std::array<double, 7> v{};
    char comma = ',';
    for (size_t i = 0; i < v.size(); ++i)
      if (!(s >> v[i]) || (i + 1 < v.size() && !(s >> comma && comma == ',')) || !std::isfinite(v[i]))
        throw Error("line " + std::to_string(number) + ": expected t,x,y,z,roll_deg,pitch_deg,yaw_deg", path.string());
    if (!samples.empty() && !(v[0] > samples.back().t))
      throw Error("line " + std::to_string(number) + ": times must increase", path.string());
    Pose p;
    p.position = {v[1], v[2], v[3]};
    p.orientation = from_rpy(Eigen::Vector3d(v[4], v[5], v[6]) * kDeg);
    samples.push_back({v[0], p});
  }
  if (samples.size() < 2) throw Error("a pose CSV needs at least two rows after its header", path.string());
  return [samples](double t) {
    if (t <= samples.front().t) return samples.front().pose;
    if (t >= samples.back().t) return samples.back().pose;
    auto it = std::upper_bound(samples.begin(), samples.end(), t, [](double x, const Sample& s) { return x < s.t; });
    const Sample& b = *it;
    const Sample& a = *(it - 1);
    return interpolate(a.pose, b.pose, (t - a.t) / (b.t - a.t));
  };
}

std::shared_ptr<PathFollower> read_path(JsonObject o, double wheelbase) {
  auto path = std::make_shared<PathFollower>();
  path->wheelbase = wheelbase;
  const Json* points = o.raw("waypoints_m");
  if (!points || !points->is_array() || points->size() < 2)
    o.fail("waypoints_m", "expected an array of at least 2 [x, y] points");
  for (size_t i = 0; i < points->size(); ++i) {
    const Json& p = (*points)[i];
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
        !std::isfinite(p[0].get<double>()) || !std::isfinite(p[1].get<double>()))
      o.fail("waypoints_m/" + std::to_string(i), "expected [x, y] in metres");
    path->waypoints.emplace_back(p[0].get<double>(), p[1].get<double>());
  }
  o.read("speed_mps", path->speed, Bounds::between(-100, 100));
  o.read("lookahead_m", path->lookahead, Bounds::positive());
  o.read("loop", path->loop);
  o.finish();
  return path;
}

}  // namespace

void read_bodies(std::vector<JsonObject> bodies, Scenario& scenario, const GroundHeight& ground,
                 const std::filesystem::path& folder) {
  for (JsonObject o : bodies) {
    ScenarioBody body;
    o.read("name", body.name);
    if (body.name.empty() || body.name == "world") o.fail("name", "a body needs a name other than \"world\"");
    for (const ScenarioBody& b : scenario.bodies)
      if (b.name == body.name) o.fail("name", "two bodies are named \"" + body.name + "\"");
    o.read_enum<std::string>("type", body.type, {{"fixed", "fixed"}, {"actor", "actor"}, {"vehicle", "vehicle"}});
    if (body.type.empty()) o.fail("type", "a body needs a type: fixed, actor or vehicle");
    Pose pose;
    if (auto p = o.object("pose", "pose")) pose = read_pose(*p, ground);
    if (body.type == "fixed") {
      RigidBodyParams params;
      params.fixed = true;
      params.initial.pose = pose;
      body.id = scenario.world.add_body(params);
    } else if (body.type == "actor") {
      ConstantVelocity v;
      o.read("velocity_mps", v.linear);
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      o.read("angular_velocity_degps", w);
      v.angular = w * kDeg;
      body.id = scenario.world.add_kinematic(pose, v);
    } else {
      BicycleParams bicycle;
      o.read("wheelbase_m", bicycle.wheelbase, Bounds::positive());
      o.read_degrees("max_steer_deg", bicycle.max_steer, {0.0, 90.0, true});
      auto inputs = o.object("inputs", "vehicle_inputs");
      auto path = o.object("path", "vehicle_path");
      const bool replay = o.has("replay_csv");
      if (int(bool(inputs)) + int(bool(path)) + int(replay) > 1)
        o.fail("", "a vehicle takes one of inputs, path or replay_csv");
      if (replay) {
        if (o.has("pose")) o.fail("pose", "a replayed vehicle takes its poses from replay_csv");
        const std::filesystem::path csv = existing_file(o, "replay_csv", folder);
        body.id = scenario.world.add_kinematic(read_pose_csv(csv, o.where("replay_csv")));
      } else {
        bicycle.max_steer = std::min(bicycle.max_steer, M_PI / 2 - 1e-6);
        body.id = scenario.world.add_vehicle(pose, bicycle);
        double speed = 0, steering = 0;
        if (inputs) {
          inputs->read("speed_mps", speed, Bounds::between(-100, 100));
          inputs->read_degrees("steering_deg", steering, Bounds::between(-90, 90));
          inputs->finish();
        }
        if (path) {
          body.path = read_path(*path, bicycle.wheelbase);
          speed = body.path->speed;
        }
        scenario.world.set_vehicle_input(body.id, speed, steering);
      }
    }
    o.finish();
    scenario.bodies.push_back(std::move(body));
  }
}

}  // namespace sensorcl::scenario
