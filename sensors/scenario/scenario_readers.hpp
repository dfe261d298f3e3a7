#pragma once
// The scenario layer's readers, one per part of a file (internal): poses,
// the scene, bodies and sensor entries. Each reads one JsonObject and
// finishes it (unknown keys fail).
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "sensorcl/sensors/scenario/json_reader.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"

namespace sensorcl {
struct ReferenceSceneInfo;
}

namespace sensorcl::scenario {

// Terrain height at (x, y) when the scenario has a reference scene.
using GroundHeight = std::function<double(double x, double y)>;

// A pose object ($defs/pose). `ground` may be empty (then "z_above_ground_m" fails).
Pose read_pose(JsonObject pose, const GroundHeight& ground);
// The pose keys of an object that has others too (a mount); does not finish
// it. Without `allow_ground`, xy_m and z_above_ground_m are not keys of it.
Pose read_pose_fields(JsonObject& o, const GroundHeight& ground, bool allow_ground);

// "scene": fills scenario.scene; returns the ground height of its reference
// scene (empty without one). Mesh files are relative to `folder`.
GroundHeight read_scene(JsonObject scene, Scenario& scenario, const std::filesystem::path& folder,
                        std::map<std::string, std::vector<InstanceId>>& instances_of_body);

// "bodies": adds them to scenario.world in order.
void read_bodies(std::vector<JsonObject> bodies, Scenario& scenario, const GroundHeight& ground,
                 const std::filesystem::path& folder);

// Body lookup for mounts: the BodyId of a name, or Error at `where`.
using BodyLookup = std::function<BodyId(const std::string& name, const std::string& where)>;

// One "sensors" entry ($defs/sensor): preset merged, parameters read, the
// sensor built with its filters.
ScenarioSensor read_sensor(JsonObject entry, const BodyLookup& bodies);

// "rig": an inline object or a file name relative to `folder`.
std::vector<ScenarioSensor> read_rig(const Json& rig, const std::string& file, const std::string& pointer,
                                     const std::filesystem::path& folder, const BodyLookup& bodies);

// The preset's JSON (type, params, noise, timing), or null for an unknown name.
const Json* find_preset(const std::string& name);

}  // namespace sensorcl::scenario
