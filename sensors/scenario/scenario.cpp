// The top of a scenario file, validation, and the path-following step
// (sensors/scenario/scenario.hpp has the format).
#include "sensorcl/sensors/scenario/scenario.hpp"

#include <cmath>

#include "sensorcl/sensors/scenario/scenario_readers.hpp"

namespace sensorcl {

namespace {

using scenario::Bounds;
using scenario::Json;
using scenario::JsonObject;

void check_version(JsonObject& top) {
  int version = 0;
  if (!top.has("sensorcl")) top.fail("sensorcl", "a SensorCL file starts with \"sensorcl\": 1 (its format version)");
  top.read("sensorcl", version, 1, 1);
}

void read_run(JsonObject o, ScenarioRunSettings& run) {
  o.read("duration_s", run.duration_s, {0.0, 1e7, true});
  o.read("step_s", run.step_s, {0.0, 10.0, true});
  o.read("seed", run.seed);
  o.read("devices", run.devices, 0, 1024);
  std::string out;
  o.read("out", out);
  if (!out.empty()) run.out = out;
  if (const Json* formats = o.raw("formats")) {
    if (!formats->is_array() || formats->empty()) o.fail("formats", "expected a list of \"files\" and/or \"mcap\"");
    run.write_files = run.write_mcap = false;
    for (const Json& f : *formats) {
      const std::string name = f.is_string() ? f.get<std::string>() : "";
      if (name == "files") run.write_files = true;
      else if (name == "mcap") run.write_mcap = true;
      else o.fail("formats", "unknown format " + f.dump() + " (files, mcap)");
    }
  }
  o.read_enum<McapCompression>("mcap_compression", run.mcap_compression,
                               {{"none", McapCompression::None}, {"zstd", McapCompression::Zstd}});
  o.read_enum<ros2::ImageFormat>(
      "mcap_images", run.mcap_images,
      {{"raw", ros2::ImageFormat::Raw}, {"png", ros2::ImageFormat::Png}, {"jpeg", ros2::ImageFormat::Jpeg}});
  o.finish();
}

std::filesystem::path folder_of(const std::filesystem::path& file) {
  const std::filesystem::path parent = file.parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

}  // namespace

const ScenarioBody& Scenario::body(const std::string& name) const {
  for (const ScenarioBody& b : bodies)
    if (b.name == name) return b;
  throw Error("no body named \"" + name + "\"", file.string());
}

// Pure pursuit on the rear axle: steer towards the point of the path one
// lookahead ahead, delta = atan(2 L sin(alpha) / lookahead).
void Scenario::step(double dt) {
  for (ScenarioBody& b : bodies) {
    if (!b.path) continue;
    const PathFollower& path = *b.path;
    const BodyState state = world.state(b.id);
    const Eigen::Vector2d position = state.pose.position.head<2>();
    const Eigen::Vector3d forward = state.pose.orientation * Eigen::Vector3d::UnitX();
    const double heading = std::atan2(forward.y(), forward.x());
    const size_t n = path.waypoints.size();
    // Advance past waypoints within the lookahead distance.
    for (size_t guard = 0; guard < n; ++guard) {
      if ((path.waypoints[b.path_target] - position).norm() > path.lookahead) break;
      if (b.path_target + 1 < n) ++b.path_target;
      else if (path.loop) b.path_target = 0;
      else break;
    }
    const Eigen::Vector2d to_target = path.waypoints[b.path_target] - position;
    const bool arrived = !path.loop && b.path_target + 1 == n && to_target.norm() <= path.lookahead;
    const double alpha = std::atan2(to_target.y(), to_target.x()) - heading;
    const double steering = std::atan2(2.0 * path.wheelbase * std::sin(alpha), std::max(path.lookahead, to_target.norm()));
    world.set_vehicle_input(b.id, arrived ? 0.0 : path.speed, steering);
  }
  world.step(dt);
}

std::unique_ptr<Scenario> load_scenario(const std::filesystem::path& file, const std::filesystem::path& rig_file) {
  auto s = std::make_unique<Scenario>();
  s->file = file;
  const std::string name = file.string();
  if (!std::filesystem::is_regular_file(file)) throw Error("scenario file not found", name);
  const Json json = scenario::read_json_file(name);
  JsonObject top(json, name, "", "scenario");
  check_version(top);
  std::string description;
  top.read("description", description);
  const std::filesystem::path folder = folder_of(file);
  std::map<std::string, std::vector<InstanceId>> instances_of_body;
  scenario::GroundHeight ground;
  if (auto scene = top.object("scene", "scene")) ground = scenario::read_scene(*scene, *s, folder, instances_of_body);
  scenario::read_bodies(top.objects("bodies", "body"), *s, ground, folder);
  // Objects carried by bodies: resolved now that the bodies exist.
  for (const auto& [body, instances] : instances_of_body) {
    const ScenarioBody* found = nullptr;
    for (const ScenarioBody& b : s->bodies)
      if (b.name == body) found = &b;
    if (!found) throw Error("an object is carried by \"" + body + "\", which is not in bodies", name + ": /scene/objects");
    for (InstanceId i : instances)
      for (ScenarioAttachment& a : s->attachments)
        if (a.instance == i) a.body = found->id;
  }
  const scenario::BodyLookup lookup = [&s](const std::string& body, const std::string& where) -> BodyId {
    for (const ScenarioBody& b : s->bodies)
      if (b.name == body) return b.id;
    throw Error("no body named \"" + body + "\" in the scenario's bodies", where);
  };
  const Json* rig = top.raw("rig");
  if (!rig && rig_file.empty()) top.fail("rig", "a scenario needs a rig (inline {\"sensors\": [...]} or a rig file name)");
  if (rig_file.empty()) s->sensors = scenario::read_rig(*rig, name, "/rig", folder, lookup);
  else s->sensors = scenario::read_rig(Json(std::filesystem::absolute(rig_file).string()), "--rig", "", "/", lookup);
  for (size_t i = 0; i < s->sensors.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (s->sensors[i].sensor->name() == s->sensors[j].sensor->name())
        throw Error("two sensors are named \"" + s->sensors[i].sensor->name() + "\"", name + ": /rig");
  if (auto run = top.object("run", "run")) read_run(*run, s->run);
  top.finish();
  return s;
}

std::string validate_file(const std::filesystem::path& file) {
  const std::string name = file.string();
  if (!std::filesystem::is_regular_file(file)) throw Error("file not found", name);
  const Json json = scenario::read_json_file(name);
  if (json.is_object() && json.contains("sensors")) {
    // A rig alone: its mounts' bodies are checked when a scenario uses it.
    const scenario::BodyLookup any = [](const std::string&, const std::string&) -> BodyId { return 0; };
    const auto sensors = scenario::read_rig(Json(file.filename().string()), name, "", folder_of(file), any);
    return "rig: " + std::to_string(sensors.size()) + " sensors";
  }
  const auto s = load_scenario(file);
  return "scenario: " + std::to_string(s->sensors.size()) + " sensors, " + std::to_string(s->bodies.size()) +
         " bodies, " + std::to_string(s->scene.instance_count()) + " scene instances";
}

}  // namespace sensorcl
