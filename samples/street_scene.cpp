// street_scene: the report's second demonstration (section 7, Figures 7.3 and
// 7.4) as an experiment. The Park Street model is not public, so a seeded
// generator builds a city street, writes it as a scenario file with its
// assets, and runs it with a sedan carrying a Table 1.1-like rig.
//
//   street_scene --out DIR [--seed N] [--seconds S] [--scenario-only] [--cost]
//
// The street (per seed; all randomness is the project's Philox stream): a
// 160 m road along +x, two lanes and a parking strip each side, textured
// (asphalt grain, a dashed centre line, solid lane edges); kerbs, sidewalks;
// buildings with textured facades (a window every 3 m, 3 m floors) of random
// width, depth and height; street lights, poles, signs and trees on the
// sidewalks; parked cars in the parking strips; moving cars in both lanes;
// pedestrians walking along the sidewalks and one crossing the road. Every
// object has a class id (the table below) and moving ones a body.
//
// The sedan (body "ego", rear axle at the origin) follows a route down the
// right lane at 8 m/s: one long-range lidar (HDL-64E on the roof) and four
// short-range ones (VLP-16 at the bumpers and flanks), four cameras (front,
// left, right, rear), a long-range radar, an IMU and a GPS.
//
// Writes to DIR:
//   street.json, street/          the generated scenario and its assets (OBJ,
//                                 MTL, PNG textures); `sensorcl run DIR/street.json`
//                                 runs it alone. scenarios/street.json is seed 1's.
//   manifest.csv, <sensor>/..., run.mcap, plan.txt
//                                 the run's outputs, as `sensorcl run` writes them
//   segmentation/<k>.png          the front camera's class channel in the legend's colours (1 Hz)
//   segmentation.csv, .gp, .png   the legend: each class's colour and share of the
//                                 pixels over the run (gnuplot)
//   clouds/intensity_<k>.png, clouds/height_<k>.png
//                                 the long-range lidar seen from behind and
//                                 above, coloured by intensity and by height (1 Hz)
//   pedestrians.csv               each pedestrian's lidar centroid per frame
//   summary.txt                   what is printed (below)
// Prints: the classes placed and those the cameras saw; for each pedestrian
// the lidar frames that saw it and its speed fitted from them against the
// truth; the run's real-time factor; with --cost, each sensor's cost (wall
// seconds per simulated second when it runs alone, and its share).
// Exit 0 when the segmentation saw every class placed and the lidar saw every
// pedestrian move; 3 when not (the run itself worked); 1 on a runtime error;
// 2 on a usage error.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/plot.hpp"
#include "sensorcl/engine/noise_stream.hpp"
#include "sensorcl/kernels/philox.h"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/scenario/scenario.hpp"
#include "sensorcl/sensors/scenario/scenario_run.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

// ---- classes ---------------------------------------------------------------

struct ClassInfo {
  uint32_t id;
  const char* name;
  uint8_t rgb[3];  // segmentation colour
};
const std::vector<ClassInfo> kClasses = {
    {1, "road", {128, 64, 128}},        {2, "sidewalk", {244, 35, 232}},   {3, "kerb", {190, 153, 153}},
    {4, "building", {70, 70, 70}},      {5, "street light", {250, 170, 30}}, {6, "pole", {153, 153, 153}},
    {7, "sign", {220, 220, 0}},         {8, "tree", {107, 142, 35}},       {9, "parked car", {0, 0, 142}},
    {10, "moving car", {0, 60, 100}},   {11, "pedestrian", {220, 20, 60}}, {12, "ego car", {119, 11, 32}}};
enum ClassId : uint32_t {
  kRoadClass = 1, kSidewalkClass, kKerbClass, kBuildingClass, kLightClass, kPoleClass,
  kSignClass, kTreeClass, kParkedClass, kMovingClass, kPedestrianClass, kEgoClass
};

const ClassInfo* class_info(uint32_t id) {
  for (const ClassInfo& c : kClasses)
    if (c.id == id) return &c;
  return nullptr;
}

// ---- the street's layout (m; x along the street, y left of its centre line) --

constexpr double kLength = 160, kLane = 3.5, kParking = 2.25, kKerb = 0.2, kKerbHeight = 0.15, kSidewalk = 3.5;
constexpr double kRoadHalf = kLane + kParking;                         // 5.7: the kerb's inner edge
constexpr double kSidewalkInner = kRoadHalf + kKerb;                  // 5.9
constexpr double kBuildingFront = kSidewalkInner + kSidewalk;          // 9.4
constexpr double kTexel = 0.125;                                       // road texture, m per texel
constexpr double kSpeed = 8, kPedestrianSpeed = 1.4;
constexpr double kCrossing = -8;  // where a pedestrian crosses: behind the ego's start, no car passes it then
constexpr double kMaxSeconds = 10;  // the layout keeps every mover on its road or sidewalk this long

// Uniform [0, 1) numbers of one named stream of the seed, element by element.
struct Draws {
  uint64_t stream;
  uint32_t next = 0;
  double operator()() { return scl_u32_to_unit_float(scl_random_u32x4(stream, 0, next++, 0).v[0]) - 0x1.0p-24; }
  double between(double a, double b) { return a + (b - a) * (*this)(); }
};

// Millimetres are enough, and keep the file readable.
double mm(double v) { return std::round(v * 1000) / 1000 + 0.0; }
Json xyz(double x, double y, double z) { return Json::array({mm(x), mm(y), mm(z)}); }

struct Street {
  Json objects = Json::array(), bodies = Json::array();
  std::set<uint32_t> classes;
  struct Walker {
    std::string name;
    uint32_t id;  // the instance id its parts carry
    Eigen::Vector2d velocity;
  };
  std::vector<Walker> pedestrians;
  uint32_t next_id = 1;

  // An object (one instance); `shape` is {"box": {...}} and the like.
  void add(const std::string& name, Json shape, const std::string& material, uint32_t class_id, Json pose,
           const std::string& body = "", uint32_t instance_id = 0) {
    Json o = {{"name", name}};
    for (auto& [k, v] : shape.items()) o[k] = v;
    if (!material.empty()) o["material"] = material;
    o["class_id"] = class_id;
    o["instance_id"] = instance_id ? instance_id : next_id++;
    if (!body.empty()) o["body"] = body;
    o["pose"] = pose;
    objects.push_back(o);
    classes.insert(class_id);
  }
  void box(const std::string& name, double sx, double sy, double sz, const std::string& material, uint32_t class_id,
           double x, double y, double z_bottom, double yaw_deg = 0, const std::string& body = "", uint32_t id = 0) {
    Json pose = {{"xyz_m", xyz(x, y, z_bottom + 0.5 * sz)}};
    if (yaw_deg != 0) pose["rpy_deg"] = xyz(0, 0, yaw_deg);
    add(name, {{"box", {{"size_m", xyz(sx, sy, sz)}}}}, material, class_id, pose, body, id);
  }
  void cylinder(const std::string& name, double r, double h, const std::string& material, uint32_t class_id, double x,
                double y, double z_bottom, const std::string& body = "", uint32_t id = 0) {
    add(name, {{"cylinder", {{"radius_m", mm(r)}, {"height_m", mm(h)}, {"segments", 12}}}}, material, class_id,
        {{"xyz_m", xyz(x, y, z_bottom)}}, body, id);
  }
  void sphere(const std::string& name, double r, const std::string& material, uint32_t class_id, double x, double y,
              double z, const std::string& body = "", uint32_t id = 0) {
    add(name, {{"sphere", {{"radius_m", mm(r)}, {"segments", 12}, {"rings", 8}}}}, material, class_id,
        {{"xyz_m", xyz(x, y, z)}}, body, id);
  }
  void mesh(const std::string& name, const std::string& file, uint32_t class_id, double x, double y, double yaw_deg = 0) {
    Json pose = {{"xyz_m", xyz(x, y, 0)}};
    if (yaw_deg != 0) pose["rpy_deg"] = xyz(0, 0, yaw_deg);
    add(name, {{"mesh", {{"file", file}, {"up_axis", "z"}, {"forward_axis", "x"}, {"recentre", "none"}}}}, "", class_id,
        pose);
  }
  // A car: a lower body and a cabin, both of one instance id and body (if any).
  void car(const std::string& name, double x, double y, double yaw_deg, const std::string& paint, uint32_t class_id,
           const std::string& body = "") {
    const uint32_t id = next_id++;
    const double c = std::cos(yaw_deg * M_PI / 180), s = std::sin(yaw_deg * M_PI / 180);
    box(name + "_body", 4.5, 1.8, 0.8, paint, class_id, x, y, 0.25, yaw_deg, body, id);
    box(name + "_cabin", 2.4, 1.6, 0.6, "glass", class_id, x - 0.3 * c, y - 0.3 * s, 1.05, yaw_deg, body, id);
  }
  void actor(const std::string& name, double x, double y, double vx, double vy) {
    Json b = {{"name", name}, {"type", "actor"}, {"pose", {{"xyz_m", xyz(x, y, 0)}}}, {"velocity_mps", xyz(vx, vy, 0)}};
    bodies.push_back(b);
  }
};

// ---- assets: textures and textured meshes ----------------------------------

void write_rgb(const fs::path& file, int w, int h, const std::function<void(int, int, uint8_t*)>& texel) {
  std::vector<uint8_t> rgb(size_t(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) texel(x, y, &rgb[(size_t(y) * w + x) * 3]);
  write_png(file, rgb, uint32_t(w), uint32_t(h), 3);
}

// The road's texture: one 12 m tile along x (u) by the road's full width (v,
// bottom row at y = -kRoadHalf): asphalt grain, a dashed centre line (3 m of
// 12), solid lines at the lanes' outer edges.
void write_road_texture(const fs::path& file, uint64_t seed) {
  Draws grain{noise_stream(seed, "street_scene", "asphalt")};
  const int w = int(12 / kTexel), h = int(2 * kRoadHalf / kTexel + 0.5);
  std::vector<double> noise(size_t(w) * h);
  for (double& n : noise) n = grain();
  write_rgb(file, w, h, [&](int x, int row, uint8_t* px) {
    const double along = (x + 0.5) * kTexel, across = kRoadHalf - (row + 0.5) * kTexel;  // rows top down
    const bool centre = std::abs(across) < 0.1 && along < 3;  // 2 texels, 0.25 m
    const bool edge = std::abs(std::abs(across) - kLane) < 0.1;
    const double g = 60 + 25 * noise[size_t(row) * w + x];
    const uint8_t v = centre || edge ? 235 : uint8_t(g);
    px[0] = v, px[1] = v, px[2] = centre || edge ? v : uint8_t(g + 4);
  });
}

// A facade bay: 3 m wide, one 3 m floor, in a wall colour with a window.
void write_facade_texture(const fs::path& file, const uint8_t wall[3]) {
  write_rgb(file, 24, 24, [&](int x, int y, uint8_t* px) {
    const bool window = x >= 6 && x < 18 && y >= 6 && y < 17;
    const bool frame = !window && x >= 5 && x < 19 && y >= 5 && y < 18;
    for (int k = 0; k < 3; ++k) px[k] = window ? uint8_t(40 + 15 * k) : frame ? 220 : wall[k];
  });
}

std::string fixed(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.4f", v);
  return s;
}

// The road: one quad over the street's length and width, u = x / 12 m, v
// across the width, material "road" (street.mtl).
void write_road_obj(const fs::path& file) {
  const double x0 = -20, x1 = kLength - 20;
  std::string obj = "# street_scene: the road (texture road.png, 12 m per tile along x)\nmtllib street.mtl\n";
  for (double y : {-kRoadHalf, kRoadHalf})
    for (double x : {x0, x1}) obj += "v " + fixed(x) + " " + fixed(y) + " 0\n";
  for (double v : {0.0, 1.0})
    for (double x : {x0, x1}) obj += "vt " + fixed(x / 12) + " " + fixed(v) + "\n";
  obj += "usemtl road\nf 1/1 2/2 4/4\nf 1/1 4/4 3/3\n";
  plot::write_file(file, obj);
}

// A building: a box from (0, 0, 0) to (w, d, h) in its own frame (x along
// the street, y away from it), its four walls tiled with 3 m x 3 m bays of
// `facade`, the roof a flat grey.
void write_building_obj(const fs::path& file, double w, double d, double h, const std::string& facade) {
  std::string obj = "# street_scene: a building, " + fixed(w) + " x " + fixed(d) + " x " + fixed(h) + " m\nmtllib street.mtl\n";
  const double corners[4][2] = {{0, 0}, {w, 0}, {w, d}, {0, d}};
  int vertices = 0, texcoords = 0;
  obj += "usemtl " + facade + "\n";
  double along = 0;  // walls wrap the texture round the building
  for (int i = 0; i < 4; ++i) {
    const double* a = corners[i];
    const double* b = corners[(i + 1) % 4];
    const double len = std::hypot(b[0] - a[0], b[1] - a[1]);
    // Outward winding: counter-clockwise seen from outside (the corners go
    // round counter-clockwise seen from above).
    for (const double* c : {a, b})
      for (double z : {0.0, h}) obj += "v " + fixed(c[0]) + " " + fixed(c[1]) + " " + fixed(z) + "\n";
    for (double u : {along, along + len})
      for (double z : {0.0, h}) obj += "vt " + fixed(u / 3) + " " + fixed(z / 3) + "\n";
    along += len;
    const int v = vertices, t = texcoords;
    const auto corner = [&](int k) { return std::to_string(v + k) + "/" + std::to_string(t + k); };
    obj += "f " + corner(1) + " " + corner(3) + " " + corner(4) + "\nf " + corner(1) + " " + corner(4) + " " + corner(2) + "\n";
    vertices += 4, texcoords += 4;
  }
  obj += "usemtl roof\n";
  for (const auto& c : corners) obj += "v " + fixed(c[0]) + " " + fixed(c[1]) + " " + fixed(h) + "\n";
  obj += "f " + std::to_string(vertices + 1) + " " + std::to_string(vertices + 2) + " " + std::to_string(vertices + 3) + "\n";
  obj += "f " + std::to_string(vertices + 1) + " " + std::to_string(vertices + 3) + " " + std::to_string(vertices + 4) + "\n";
  plot::write_file(file, obj);
}

const uint8_t kWalls[3][3] = {{180, 150, 120}, {150, 160, 170}, {200, 190, 160}};

void write_assets(const fs::path& dir, uint64_t seed) {
  fs::create_directories(dir);
  write_road_texture(dir / "road.png", seed);
  std::string mtl = "# street_scene materials\nnewmtl road\nmap_Kd road.png\nnewmtl roof\nKd 0.35 0.35 0.35\n";
  for (int k = 0; k < 3; ++k) {
    const std::string name = "facade" + std::to_string(k);
    write_facade_texture(dir / (name + ".png"), kWalls[k]);
    mtl += "newmtl " + name + "\nmap_Kd " + name + ".png\n";
  }
  plot::write_file(dir / "street.mtl", mtl);
  write_road_obj(dir / "road.obj");
}

// ---- the generator -----------------------------------------------------------

Json materials() {
  const auto m = [](const char* name, Json albedo, double lidar, double rho, double n) {
    return Json{{"name", name}, {"albedo", albedo}, {"lidar_reflectance", lidar}, {"radar_reflectivity", rho},
                {"radar_exponent", n}};
  };
  return Json::array({m("concrete", xyz(0.62, 0.6, 0.56), 0.35, 0.5, 4), m("kerb_stone", xyz(0.75, 0.75, 0.72), 0.45, 0.5, 2),
                      m("metal", xyz(0.4, 0.42, 0.45), 0.5, 3, 1), m("sign_face", xyz(0.9, 0.85, 0.1), 0.9, 3, 1),
                      m("lamp", xyz(1.0, 0.95, 0.8), 0.6, 1, 1), m("bark", xyz(0.3, 0.2, 0.12), 0.3, 0.3, 1),
                      m("leaves", xyz(0.2, 0.45, 0.15), 0.45, 0.2, 0),  m("paint_red", xyz(0.55, 0.08, 0.08), 0.6, 4, 1),
                      m("paint_blue", xyz(0.1, 0.2, 0.55), 0.6, 4, 1), m("paint_white", xyz(0.85, 0.85, 0.85), 0.7, 4, 1),
                      m("paint_grey", xyz(0.35, 0.36, 0.38), 0.5, 4, 1), m("glass", xyz(0.08, 0.1, 0.12), 0.1, 1, 4),
                      m("cloth", xyz(0.25, 0.3, 0.45), 0.4, 0.3, 0),    m("skin", xyz(0.75, 0.55, 0.45), 0.5, 0.3, 0)});
}

Json rig() {
  const auto light = Json::array({{{"type", "directional"}, {"direction", xyz(-0.5, -0.35, -0.8)}, {"irradiance_rgb", xyz(1.6, 1.6, 1.55)}}});
  Json sensors = Json::array();
  const auto lidar = [&](const char* name, const char* preset, Json xyz_m, double yaw) {
    Json mount = {{"body", "ego"}, {"xyz_m", xyz_m}};
    if (yaw != 0) mount["rpy_deg"] = xyz(0, 0, yaw);
    sensors.push_back({{"name", name}, {"preset", preset}, {"mount", mount}});
  };
  lidar("lidar_long", "HDL-64E", xyz(1.2, 0, 1.95), 0);
  lidar("lidar_front", "VLP-16", xyz(3.8, 0, 0.55), 0);
  lidar("lidar_rear", "VLP-16", xyz(-1.0, 0, 0.55), 180);
  lidar("lidar_left", "VLP-16", xyz(1.4, 1.0, 0.6), 90);
  lidar("lidar_right", "VLP-16", xyz(1.4, -1.0, 0.6), -90);
  // At the cabin's edges (cabin: x -0.15 .. 2.35, half width 0.825, top 1.55 m).
  const struct {
    const char* name;
    double x, y, yaw;
  } cameras[4] = {{"camera_front", 2.4, 0, 0}, {"camera_left", 1.1, 0.85, 90}, {"camera_rear", -0.2, 0, 180},
                  {"camera_right", 1.1, -0.85, -90}};
  for (const auto& camera : cameras) {
    Json mount = {{"body", "ego"}, {"xyz_m", xyz(camera.x, camera.y, 1.5)}};
    if (camera.yaw != 0) mount["rpy_deg"] = xyz(0, 0, camera.yaw);
    sensors.push_back({{"name", camera.name},
                       {"type", "camera"},
                       {"mount", mount},
                       {"timing", {{"rate_hz", 10}}},
                       {"params",
                        {{"width_px", 480},
                         {"height_px", 270},
                         {"lens", {{"model", "pinhole"}, {"hfov_deg", 90}}},
                         {"lights", light},
                         {"ambient_rgb", xyz(0.35, 0.35, 0.37)},
                         {"sky_rgb", xyz(0.55, 0.7, 0.9)},
                         {"max_range_m", 300}}},
                       {"filters", Json::array({{{"type", "srgb"}}, {{"type", "to_rgba8"}}})}});
  }
  sensors.push_back({{"name", "radar_front"}, {"preset", "ARS408-far"}, {"mount", {{"body", "ego"}, {"xyz_m", xyz(3.75, 0, 0.5)}}}});
  sensors.push_back({{"name", "imu"}, {"preset", "tactical"}, {"mount", {{"body", "ego"}, {"xyz_m", xyz(1.4, 0, 0.5)}}}});
  sensors.push_back({{"name", "gps"},
                     {"type", "gps"},
                     {"mount", {{"body", "ego"}, {"xyz_m", xyz(1.0, 0, 1.5)}}},
                     {"timing", {{"rate_hz", 10}, {"lag_s", 0.1}}},
                     {"noise", {{"white_stddev", xyz(0.5, 0.5, 1.0)}}}});
  return {{"description", "a sedan with a Table 1.1-like rig: one long- and four short-range lidars, four cameras, a radar, an IMU, a GPS"},
          {"sensors", sensors}};
}

// The street for `seed`; its buildings are written to `assets` as OBJ files
// (the road and the textures by write_assets).
Street make_street(uint64_t seed, const fs::path& assets) {
  Street s;
  Draws u{noise_stream(seed, "street_scene", "layout")};
  const double x0 = -20, x1 = kLength - 20;
  s.mesh("road", "street/road.obj", kRoadClass, 0, 0);
  for (double side : {-1.0, 1.0}) {
    const std::string tag = side < 0 ? "right" : "left";
    s.box("kerb_" + tag, kLength, kKerb, kKerbHeight, "kerb_stone", kKerbClass, x0 + kLength / 2,
          side * (kRoadHalf + kKerb / 2), 0);
    s.box("sidewalk_" + tag, kLength, kSidewalk, kKerbHeight, "concrete", kSidewalkClass, x0 + kLength / 2,
          side * (kSidewalkInner + kSidewalk / 2), 0);
    // Buildings: widths 8-20 m with gaps of 0-3 m, depths 8-14 m, 2-8 floors.
    int k = 0;
    for (double x = x0 + 3 * u(); x < x1 - 8; ++k) {
      const double w = std::min(std::round(u.between(8, 20)), x1 - x), d = std::round(u.between(8, 14));
      const double h = 3 * std::floor(u.between(2, 9));
      const std::string file = "building_" + tag + "_" + std::to_string(k) + ".obj";
      write_building_obj(assets / file, w, d, h, "facade" + std::to_string(int(u() * 3)));
      // Local y points away from the street: turned 180 deg on the right side.
      if (side > 0) s.mesh("building_" + tag + "_" + std::to_string(k), "street/" + file, kBuildingClass, x, kBuildingFront);
      else s.mesh("building_" + tag + "_" + std::to_string(k), "street/" + file, kBuildingClass, x + w, -kBuildingFront, 180);
      x += w + std::round(u.between(0, 3));
    }
    // Street lights every 24 m (staggered between the sides), an arm over the road.
    const double kerb_side = side * (kSidewalkInner + 0.5);
    for (double x = x0 + (side < 0 ? 10 : 22); x < x1; x += 24) {
      const std::string name = "light_" + tag + "_" + std::to_string(int(x));
      s.cylinder(name + "_pole", 0.1, 7.5, "metal", kLightClass, x, kerb_side, kKerbHeight);
      s.box(name + "_arm", 0.12, 1.6, 0.12, "metal", kLightClass, x, kerb_side - side * 0.8, kKerbHeight + 7.3);
      s.box(name + "_lamp", 0.6, 0.35, 0.15, "lamp", kLightClass, x, kerb_side - side * 1.5, kKerbHeight + 7.15);
    }
    // Between the lights, every 8 m: a tree (half), a pole, a sign, or nothing.
    for (double x = x0 + 4; x < x1; x += 8) {
      const double from_light = std::fmod(x - x0 - (side < 0 ? 10 : 22) + 240, 24.0);
      if (from_light < 4.5 || from_light > 24 - 4.5 || std::abs(x - kCrossing) < 1.5) continue;  // a light, the crossing
      const double r = u();
      const std::string name = tag + "_" + std::to_string(int(x));
      const double y = side * (kSidewalkInner + 0.6);
      if (r < 0.5) {
        const double crown = u.between(0.9, 1.2);  // clear of the facades 3.5 m from the kerb
        s.cylinder("tree_" + name + "_trunk", 0.16, 2.6, "bark", kTreeClass, x, side * (kSidewalkInner + 2.2), kKerbHeight);
        s.sphere("tree_" + name + "_crown", crown, "leaves", kTreeClass, x, side * (kSidewalkInner + 2.2),
                 kKerbHeight + 2.4 + crown * 0.8);
      } else if (r < 0.65) {
        s.cylinder("pole_" + name, 0.14, 9, "metal", kPoleClass, x, y, kKerbHeight);
      } else if (r < 0.8) {
        s.cylinder("sign_" + name + "_post", 0.04, 2.3, "metal", kSignClass, x, y, kKerbHeight);
        s.box("sign_" + name + "_plate", 0.04, 0.7, 0.7, "sign_face", kSignClass, x, y, kKerbHeight + 2.2, side < 0 ? 0 : 180);
      }
    }
  }
  // Every kind placed at least once within the first 40 m the ego drives.
  s.cylinder("pole_fixed", 0.14, 9, "metal", kPoleClass, 18, -(kSidewalkInner + 0.6), kKerbHeight);
  s.cylinder("sign_fixed_post", 0.04, 2.3, "metal", kSignClass, 26, -(kSidewalkInner + 0.6), kKerbHeight);
  s.box("sign_fixed_plate", 0.04, 0.7, 0.7, "sign_face", kSignClass, 26, -(kSidewalkInner + 0.6), kKerbHeight + 2.2);
  s.cylinder("tree_fixed_trunk", 0.16, 2.6, "bark", kTreeClass, 34, kSidewalkInner + 2.2, kKerbHeight);
  s.sphere("tree_fixed_crown", 1.1, "leaves", kTreeClass, 34, kSidewalkInner + 2.2, kKerbHeight + 3.3);

  // Parked cars: slots of 7 m in both parking strips, two in three taken,
  // the crossing's slot kept free.
  const char* paints[4] = {"paint_red", "paint_blue", "paint_white", "paint_grey"};
  for (double side : {-1.0, 1.0})
    for (double x = x0 + 6; x < x1 - 4; x += 7) {
      const double r = u(), paint = u();
      if (r > 0.67 || std::abs(x - kCrossing) < 5) continue;
      s.car("parked_" + std::string(side < 0 ? "right_" : "left_") + std::to_string(int(x + 20)), x + u.between(-0.6, 0.6),
            side * (kLane + kParking / 2), side < 0 ? 0 : 180, paints[int(paint * 4)], kParkedClass);
    }
  // Moving cars: one ahead of the ego in its lane at its speed, two oncoming
  // (on the road for kMaxSeconds).
  const struct {
    const char* name;
    double x, y, v;
  } traffic[3] = {{"lead", 30, -kLane / 2, kSpeed}, {"oncoming_0", 80, kLane / 2, -10}, {"oncoming_1", 115, kLane / 2, -9}};
  for (const auto& t : traffic) {
    s.actor(t.name, t.x, t.y, t.v, 0);
    s.car(t.name, 0, 0, t.v < 0 ? 180 : 0, paints[int(u() * 4)], kMovingClass, t.name);
  }
  // Pedestrians: two walking along each sidewalk, each in a lane of its own
  // (clear of the posts and the trees), starting 10-30 m ahead, within the
  // lidar's reach while the ego passes; one crossing the road at 1.3 m/s
  // from the left sidewalk, on the right one by kMaxSeconds (it walks at road
  // level throughout, 15 cm into the sidewalks).
  for (int k = 0; k < 5; ++k) {
    const bool crossing = k == 4;
    const double side = crossing ? 1 : (k % 2 ? 1 : -1);
    const int lane = k / 2;
    const double x = crossing ? kCrossing : u.between(10 + 12 * lane, 18 + 12 * lane);
    const double y = crossing ? kRoadHalf + 0.5 : side * (kSidewalkInner + 1.0 + 0.6 * lane);
    const double speed = crossing ? 1.3 : kPedestrianSpeed * u.between(0.85, 1.15);
    const double heading = crossing ? -M_PI / 2 : (u() < 0.5 ? 0 : M_PI);
    const Eigen::Vector2d v(mm(speed * std::cos(heading)), mm(speed * std::sin(heading)));
    const std::string name = "pedestrian_" + std::to_string(k);
    const double z = crossing ? 0 : kKerbHeight;
    s.actor(name, x, y, v.x(), v.y());
    const uint32_t id = s.next_id++;
    s.cylinder(name + "_body", 0.22, 1.45, "cloth", kPedestrianClass, 0, 0, z, name, id);
    s.sphere(name + "_head", 0.12, "skin", kPedestrianClass, 0, 0, z + 1.6, name, id);
    s.pedestrians.push_back({name, id, v});
  }
  // The ego sedan (rear axle at its body's origin).
  s.box("ego_body", 4.6, 1.85, 0.85, "paint_white", kEgoClass, 1.4, 0, 0.25, 0, "ego");
  s.box("ego_cabin", 2.5, 1.65, 0.45, "glass", kEgoClass, 1.1, 0, 1.1, 0, "ego");
  s.bodies.push_back({{"name", "ego"},
                      {"type", "vehicle"},
                      {"wheelbase_m", 2.8},
                      {"pose", {{"xyz_m", xyz(0, -kLane / 2, 0)}}},
                      {"path", {{"waypoints_m", Json::array({{0, -kLane / 2}, {x1 - 10, -kLane / 2}})}, {"speed_mps", kSpeed}}}});
  return s;
}

// Writes DIR/street.json and DIR/street/; returns the street (its classes and pedestrians).
Street write_scenario(const fs::path& dir, uint64_t seed, double seconds) {
  write_assets(dir / "street", seed);
  Street street = make_street(seed, dir / "street");
  Json scenario = {
      {"sensorcl", 1},
      {"description", "A procedural city street (samples/street_scene.cpp, seed " + std::to_string(seed) +
                          "): a textured two-lane road with parking strips, kerbs and sidewalks, buildings with "
                          "textured facades, street lights, poles, signs, trees, parked and moving cars, pedestrians "
                          "walking and crossing; a sedan with a Table 1.1-like rig drives down the right lane at 8 m/s."},
      {"scene", {{"materials", materials()}, {"objects", street.objects}}},
      {"bodies", street.bodies},
      {"rig", rig()},
      {"run", {{"duration_s", seconds}, {"step_s", 0.01}, {"seed", seed}, {"out", "out/street"}, {"formats", {"files", "mcap"}}}}};
  plot::write_file(dir / "street.json", scenario.dump(1) + "\n");
  return street;
}

// ---- figures -----------------------------------------------------------------

std::vector<uint8_t> segmentation_image(const Channel& classes, std::map<uint32_t, uint64_t>& pixels) {
  std::vector<uint8_t> rgb;
  rgb.reserve(size_t(classes.width) * classes.height * 3);
  for (size_t i = 0; i < size_t(classes.width) * classes.height; ++i) {
    const uint32_t id = classes.values<uint32_t>()[i];
    const ClassInfo* c = class_info(id);
    ++pixels[c ? id : 0];
    for (int k = 0; k < 3; ++k) rgb.push_back(c ? c->rgb[k] : 0);
  }
  return rgb;
}

// The cloud seen from a virtual camera 15 m behind and 10 m above the lidar,
// looking ahead and 30 deg down (as Fig. 7.4), coloured by `value` in [0, 1]
// (blue .. green .. red); the nearest point of a pixel wins.
std::vector<uint8_t> cloud_image(const std::vector<LidarPoint>& points, int width, int height,
                                 const std::function<double(const LidarPoint&)>& value) {
  std::vector<uint8_t> rgb(size_t(width) * height * 3, 16);
  std::vector<float> nearest(size_t(width) * height, INFINITY);
  const Eigen::Vector3d eye(-15, 0, 10);
  const double pitch = 30 * M_PI / 180, focal = 0.5 * width / std::tan(35 * M_PI / 180);
  for (const LidarPoint& p : points) {
    const Eigen::Vector3d d = Eigen::Vector3d(p.x, p.y, p.z) - eye;
    const double ahead = d.x() * std::cos(pitch) - d.z() * std::sin(pitch);  // camera frame: x ahead, z up
    const double up = d.x() * std::sin(pitch) + d.z() * std::cos(pitch);
    if (ahead < 0.5) continue;
    const int col = int(std::floor(0.5 * width - focal * d.y() / ahead));
    const int row = int(std::floor(0.5 * height - focal * up / ahead));
    if (col < 0 || row < 0 || col >= width || row >= height || ahead >= nearest[size_t(row) * width + col]) continue;
    nearest[size_t(row) * width + col] = float(ahead);
    const double h = std::clamp(value(p), 0.0, 1.0);
    uint8_t* px = &rgb[(size_t(row) * width + col) * 3];
    px[0] = uint8_t(255 * h), px[1] = uint8_t(255 * (1 - std::abs(2 * h - 1))), px[2] = uint8_t(255 * (1 - h));
  }
  return rgb;
}

std::string frame_file(uint64_t k) {
  char name[32];
  std::snprintf(name, sizeof name, "%06llu.png", static_cast<unsigned long long>(k));
  return name;
}

void write_legend(const fs::path& out, const std::map<uint32_t, uint64_t>& pixels) {
  uint64_t total = 0;
  for (const auto& [id, n] : pixels) total += n;
  std::string csv = "class_id,name,rgb,hex,pixel_share_percent\n";  // rgb: 0xRRGGBB as a decimal (gnuplot reads no hex)
  for (const ClassInfo& c : kClasses) {
    char line[160];
    const auto it = pixels.find(c.id);
    std::snprintf(line, sizeof line, "%u,\"%s\",%u,%02x%02x%02x,%.4f\n", c.id, c.name,
                  (uint32_t(c.rgb[0]) << 16) | (uint32_t(c.rgb[1]) << 8) | c.rgb[2], c.rgb[0], c.rgb[1], c.rgb[2],
                  100.0 * double(it == pixels.end() ? 0 : it->second) / double(std::max<uint64_t>(total, 1)));
    csv += line;
  }
  plot::write_file(out / "segmentation.csv", csv);
  plot::write_file(out / "segmentation.gp",
                   "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo size 640,420\n} else {\n"
                   "  set terminal png size 640,420\n}\nset output 'segmentation.png'\nset datafile separator ','\n"
                   "set title 'segmentation legend: class colours and share of the cameras'' pixels'\n"
                   "set style fill solid 1.0 border lc rgb '#202020'\nset yrange [0:13] reverse\nset ytics nomirror\n"
                   "set xlabel 'share of pixels, % (log)'\nset logscale x\nset xrange [0.001:100]\nset key off\n"
                   "plot 'segmentation.csv' every ::1 using ($5 > 0.001 ? $5 : 0.001):1:(0.001):($5 > 0.001 ? $5 : 0.001):"
                   "($1 - 0.4):($1 + 0.4):3:ytic(2) with boxxyerror lc rgb variable\n");
  if (plot::have_gnuplot() && !plot::run_gnuplot(out, "segmentation.gp")) std::fprintf(stderr, "street_scene: gnuplot failed\n");
}

// ---- per-sensor cost -----------------------------------------------------------

struct Cost {
  std::string name;
  double wall_per_sim = 0;
};

// Each sensor alone for `seconds`, no outputs: wall seconds per simulated second.
std::vector<Cost> sensor_costs(const fs::path& out, double seconds) {
  const Json scenario = Json::parse(std::ifstream(out / "street.json"));
  std::vector<Cost> costs;
  for (const Json& entry : scenario["rig"]["sensors"]) {
    const fs::path rig_file = out / "cost" / (entry["name"].get<std::string>() + ".rig.json");
    fs::create_directories(rig_file.parent_path());
    plot::write_file(rig_file, Json{{"sensorcl", 1}, {"sensors", Json::array({entry})}}.dump(1));
    auto alone = load_scenario(out / "street.json", rig_file);
    ScenarioRunOptions options;
    options.seconds = seconds;
    options.files = false, options.mcap = false;
    options.out = out / "cost" / "run";
    const auto summary = run_scenario(*alone, options);
    costs.push_back({entry["name"].get<std::string>(), summary.wall_s / summary.simulated_s});
  }
  return costs;
}

// ---- the run -------------------------------------------------------------------

struct Options {
  std::string out = "out/street_scene";
  uint64_t seed = 1;
  double seconds = 4;
  bool scenario_only = false, cost = false;
};

struct Sighting {
  double t;
  Eigen::Vector2d centroid;
};

int run(const Options& o) {
  const fs::path out = o.out;
  fs::create_directories(out);
  const Street street = write_scenario(out, o.seed, o.seconds);
  if (o.scenario_only) {
    std::printf("street_scene: wrote %s with %zu objects, %zu bodies\n", (out / "street.json").c_str(),
                street.objects.size(), street.bodies.size());
    return 0;
  }
  auto scenario = load_scenario(out / "street.json");
  std::map<uint32_t, uint32_t> walker_of_user_id;  // instance user id -> pedestrian index
  for (size_t k = 0; k < street.pedestrians.size(); ++k) walker_of_user_id[street.pedestrians[k].id] = uint32_t(k);
  const Scene& scene = scenario->scene;

  fs::create_directories(out / "segmentation");
  fs::create_directories(out / "clouds");
  std::map<uint32_t, uint64_t> pixels;  // class -> pixels over every camera frame
  std::vector<std::vector<Sighting>> seen(street.pedestrians.size());
  std::string centroids = "pedestrian,t,x,y,points\n";
  ScenarioRunOptions options;
  options.out = out;
  options.on_frame = [&](const Frame& f) {
    if (const Channel* classes = f.find("class"); classes && f.find("rgba8")) {
      const auto rgb = segmentation_image(*classes, pixels);
      if (f.sensor_name == "camera_front" && f.sequence % 10 == 0)
        write_png(out / "segmentation" / frame_file(f.sequence), rgb, classes->width, classes->height, 3);
    }
    if (f.sensor_name != "lidar_long") return;
    const auto points = lidar_points(f);
    if (f.sequence % 10 == 0) {
      write_png(out / "clouds" / ("intensity_" + frame_file(f.sequence)),
                cloud_image(points, 800, 450, [](const LidarPoint& p) { return p.intensity / 0.6; }), 800, 450, 3);
      write_png(out / "clouds" / ("height_" + frame_file(f.sequence)),  // ground (1.95 m below) to 4 m above it
                cloud_image(points, 800, 450, [](const LidarPoint& p) { return (p.z + 1.95) / 4.0; }), 800, 450, 3);
    }
    // Each pedestrian's centroid in the world, every point at its own time's pose.
    std::vector<Eigen::Vector3d> sum(street.pedestrians.size(), Eigen::Vector3d::Zero());
    std::vector<uint32_t> count(street.pedestrians.size(), 0);
    const double span = std::max(f.end - f.start, 1e-9);
    for (const LidarPoint& p : points) {
      if (p.instance == kNoLidarId || p.class_id != kPedestrianClass) continue;
      const auto it = walker_of_user_id.find(scene.instance(p.instance).user_id);
      if (it == walker_of_user_id.end()) continue;
      const Pose pose = f.pose_at(p.time / span);
      sum[it->second] += pose.position + pose.orientation * Eigen::Vector3d(p.x, p.y, p.z);
      ++count[it->second];
    }
    for (size_t k = 0; k < seen.size(); ++k) {
      if (count[k] < 5) continue;
      const Eigen::Vector2d c = (sum[k] / count[k]).head<2>();
      seen[k].push_back({0.5 * (f.start + f.end), c});
      char line[128];
      std::snprintf(line, sizeof line, "%zu,%.3f,%.4f,%.4f,%u\n", k, 0.5 * (f.start + f.end), c.x(), c.y(), count[k]);
      centroids += line;
    }
  };
  const ScenarioRunSummary summary = run_scenario(*scenario, options);
  plot::write_file(out / "pedestrians.csv", centroids);
  write_legend(out, pixels);

  std::string report;
  const auto say = [&report](const std::string& line) {
    std::printf("%s\n", line.c_str());
    report += line + "\n";
  };
  char line[256];
  bool ok = true;
  std::string placed, missing;
  for (uint32_t id : street.classes) {
    placed += std::string(placed.empty() ? "" : ", ") + class_info(id)->name;
    if (!pixels.count(id)) missing += std::string(missing.empty() ? "" : ", ") + class_info(id)->name, ok = false;
  }
  say("classes placed: " + std::to_string(street.classes.size()) + " (" + placed + ")");
  say("classes the cameras saw: " + std::to_string(street.classes.size() - std::count(missing.begin(), missing.end(), ',') -
                                                   (missing.empty() ? 0 : 1)) +
      (missing.empty() ? " (all)" : " (missing: " + missing + ")"));
  for (size_t k = 0; k < seen.size(); ++k) {
    const auto& s = seen[k];
    const Eigen::Vector2d truth = street.pedestrians[k].velocity;
    Eigen::Vector2d fitted(NAN, NAN);
    if (s.size() >= 2) {  // least-squares velocity of the centroids against time
      double mt = 0;
      Eigen::Vector2d mc = Eigen::Vector2d::Zero();
      for (const Sighting& x : s) mt += x.t, mc += x.centroid;
      mt /= double(s.size()), mc /= double(s.size());
      double stt = 0;
      Eigen::Vector2d stc = Eigen::Vector2d::Zero();
      for (const Sighting& x : s) stt += (x.t - mt) * (x.t - mt), stc += (x.t - mt) * (x.centroid - mc);
      fitted = stc / stt;
    }
    const double error = (fitted - truth).norm();
    const bool moved = s.size() >= 3 && error < 0.25 * truth.norm();
    ok = ok && moved;
    std::snprintf(line, sizeof line,
                  "%s: lidar frames %zu, velocity fitted (%.2f, %.2f) m/s, truth (%.2f, %.2f), error %.2f m/s: %s",
                  street.pedestrians[k].name.c_str(), s.size(), fitted.x(), fitted.y(), truth.x(), truth.y(), error,
                  moved ? "seen moving" : "NOT seen moving");
    say(line);
  }
  std::snprintf(line, sizeof line, "real-time factor %.3f (%.2f s simulated in %.2f s wall, %zu sensors)",
                summary.real_time_factor, summary.simulated_s, summary.wall_s, summary.sensors.size());
  say(line);
  if (o.cost) {
    const auto costs = sensor_costs(out, std::min(o.seconds, 1.0));
    double total = 0;
    for (const Cost& c : costs) total += c.wall_per_sim;
    for (const Cost& c : costs) {
      std::snprintf(line, sizeof line, "cost %-13s %7.3f s wall per simulated s alone, %5.1f %%", c.name.c_str(),
                    c.wall_per_sim, 100 * c.wall_per_sim / total);
      say(line);
    }
  }
  plot::write_file(out / "summary.txt", report);
  return ok ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  cli::CommandLine cmd("street_scene",
                       "a procedural city street with a sedan's sensor rig (report section 7): segmentation, point "
                       "clouds, MCAP, real-time factor");
  cmd.option("--out", "DIR", "output folder (default out/street_scene)", &o.out);
  cmd.option("--seed", "N", "the street's layout and every sensor's noise (default 1)", &o.seed, cli::kAnySeed);
  cmd.option("--seconds", "S", "simulated seconds (default 4)", &o.seconds, cli::Range{0.1, kMaxSeconds});
  cmd.flag("--scenario-only", "write DIR/street.json and its assets, run nothing", &o.scenario_only);
  cmd.flag("--cost", "also time each sensor alone (min(S, 1) simulated seconds each)", &o.cost);
  cmd.parse(argc, argv);
  return cmd.run([&] { return run(o); });
}
