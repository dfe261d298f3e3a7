// track_navigation: the report's first demonstration (section 7, Figures 7.1
// and 7.2) as an experiment. A 1:6 scale car drives a closed track it has
// never seen, steered by a controller that gets nothing but its lidar's
// frames.
//
//   track_navigation --out DIR --seed N [--laps L] [--lidar-samples S] [--noise X]
//                    [--fog-mor M] [--no-images]
//
// The track (per seed): a smooth random closed curve, r(theta) = R0 (1 +
// sum over k = 2..4 of a_k cos(k theta + phi_k)), 2 m wide, cones every
// metre along both edges, boxes of clutter outside, on a ground plane. All
// randomness is the project's Philox stream keyed by the seed.
//
// The car: a kinematic bicycle (wheelbase 0.45 m, 0.6 x 0.3 m), a VLP-16
// (preset figures, scanning 0.1 s per turn) 0.25 m up, a first-person
// grayscale camera (Fig. 7.1b) and an RGB chase camera behind it
// (Fig. 7.1a).
//
// The controller never sees the track. At each step it may read the lidar
// frames available by then (lag honoured: a frame reaches it at its
// availability time). Per frame it
//   1. keeps returns 10 to 45 cm above the ground it stands on (range noise
//      lifts ground returns only a few cm), of intensity 0.12 or more (fog's
//      soft returns are weaker), within 7 m; moves each to the frame's end by
//      dead reckoning (its own speed and steering: the scan takes 0.1 s);
//      and clusters them on a 0.25 m grid, 3 points at least;
//   2. finds the arc of constant curvature, up to 2.5 m long, with the most
//      clearance from the clusters: it tells left cones from right ones;
//   3. pairs each left cluster with the nearest right one into a centre
//      point, and steers by pure pursuit to the centre point nearest 2 m
//      ahead (the arc's point there when none);
//   4. sets its speed from that curvature, v = min(2.5, sqrt(1.5 / kappa)) m/s.
// Between frames it dead-reckons the target.
//
// Evaluation (from the true poses, never shown to the controller): progress
// along the centre line, laps, the least clearance between the car's
// rectangle and a cone, and the cones touched. A lap fails when the car
// leaves the track by more than 1 m or takes three times the lap at 1 m/s.
//
// Prints per lap:  lap 1 seed N completed yes min_clearance_m 0.42 cones_hit 0 lap_time_s 38.2
// Writes to DIR:
//   first_person/*.png, chase/*.png    the two cameras, 1 Hz (not with --no-images)
//   clouds/*.png       top-down lidar point clouds coloured by height, 1 Hz (Fig. 7.2)
//   track.csv, track.gp, track.png      cones, cones the lidar found, driven path (gnuplot)
//   run.mcap           the lidar, the cameras and /tf
// Exit 0 when every lap completed without a touched cone, 3 when not (the
// run itself worked), 1 on a runtime error, 2 on a usage error.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/plot.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/noise_stream.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/philox.h"
#include "sensorcl/scene/atmosphere.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/mcap_recorder.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;
using Vec2 = Eigen::Vector2d;

namespace {

constexpr double kPi = M_PI;
constexpr double kWidth = 2.0, kConeSpacing = 1.0, kConeRadius = 0.1, kConeHeight = 0.3;
constexpr double kWheelbase = 0.45, kCarLength = 0.6, kCarWidth = 0.3, kMaxSteer = 0.5;
constexpr double kLidarHeight = 0.25, kLidarForward = 0.3;
constexpr double kMinIntensity = 0.12;  // fog's soft returns stay below it, cones above
constexpr double kStep = 0.01, kLookahead = 2.0, kMaxSpeed = 2.5, kLateralAccel = 1.5;

// ---- the track -------------------------------------------------------------

struct Track {
  std::vector<Vec2> centre;  // closed, about 5 cm apart
  double length = 0;
  std::vector<Vec2> cones;
};

// Uniform [0, 1) numbers of the seed's stream, element by element.
struct Draws {
  uint64_t stream;
  uint32_t next = 0;
  double operator()() { return scl_u32_to_unit_float(scl_random_u32x4(stream, 0, next++, 0).v[0]) - 0x1.0p-24; }
};

Track make_track(uint64_t seed) {
  Draws u{noise_stream(seed, "track_navigation", "track")};
  double a[5] = {0, 0, 0, 0, 0}, phi[5] = {0, 0, 0, 0, 0};
  for (int k = 2; k <= 4; ++k) a[k] = (u() * 2 - 1) * 0.25 / k, phi[k] = u() * 2 * kPi;
  const double r0 = 9 + 3 * u();
  const auto point = [&](double t) {
    double r = 1;
    for (int k = 2; k <= 4; ++k) r += a[k] * std::cos(k * t + phi[k]);
    return Vec2(r0 * r * std::cos(t), r0 * r * std::sin(t));
  };
  Track track;
  const int n = 2000;
  for (int i = 0; i < n; ++i) track.centre.push_back(point(2 * kPi * i / n));
  for (int i = 0; i < n; ++i) track.length += (track.centre[(i + 1) % n] - track.centre[i]).norm();
  // Cones along both edges at (about) equal arc length.
  for (double side : {-1.0, 1.0}) {
    double since = kConeSpacing;
    for (int i = 0; i < n; ++i) {
      const Vec2 d = (track.centre[(i + 1) % n] - track.centre[i]);
      since += d.norm();
      if (since < kConeSpacing) continue;
      since = 0;
      const Vec2 left(-d.y() / d.norm(), d.x() / d.norm());  // anticlockwise track: left is the infield
      track.cones.push_back(track.centre[i] + side * 0.5 * kWidth * left);
    }
  }
  return track;
}

double distance_to_centre(const Track& t, const Vec2& p, size_t* nearest = nullptr) {
  double best = INFINITY;
  for (size_t i = 0; i < t.centre.size(); ++i) {
    const double d = (t.centre[i] - p).norm();
    if (d < best) best = d, nearest ? *nearest = i : 0;
  }
  return best;
}

void build_scene(Scene& scene, const Track& track, uint64_t seed) {
  Mesh ground = make_plane(80, 80);
  ground.materials[0].albedo = {0.35f, 0.35f, 0.33f};
  ground.materials[0].lidar_reflectance = 0.2f;
  scene.add_instance(scene.add_mesh(ground, "ground"), Eigen::Affine3f::Identity(), 0, 1);
  Mesh cone = make_cone(float(kConeRadius), float(kConeHeight), 12);
  cone.materials[0].albedo = {0.9f, 0.35f, 0.05f};
  cone.materials[0].lidar_reflectance = 0.6f;
  const MeshId cone_mesh = scene.add_mesh(cone, "cone");
  for (const Vec2& c : track.cones)
    scene.add_instance(cone_mesh, Eigen::Affine3f(Eigen::Translation3f(float(c.x()), float(c.y()), 0)), 0, 2);
  // Clutter: boxes well outside the track (and inside the infield).
  Draws u{noise_stream(seed, "track_navigation", "clutter")};
  Mesh box = make_box(Eigen::Vector3f(0.3f, 0.3f, 0.4f));
  box.materials[0].albedo = {0.3f, 0.4f, 0.6f};
  const MeshId box_mesh = scene.add_mesh(box, "clutter");
  for (int placed = 0, tries = 0; placed < 24 && tries < 1000; ++tries) {
    const Vec2 p(30 * (2 * u() - 1), 30 * (2 * u() - 1));
    if (distance_to_centre(track, p) < 0.5 * kWidth + 2.5) continue;
    const float yaw = float(u() * kPi);
    scene.add_instance(box_mesh,
                       Eigen::Affine3f(Eigen::Translation3f(float(p.x()), float(p.y()), 0.4f) *
                                       Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ())),
                       0, 3);
    ++placed;
  }
  scene.set_atmosphere(Atmosphere{});
}

// ---- the controller (lidar only) -------------------------------------------

// Planar motion of the car at speed v and curvature kappa over dt, in its
// frame at the start: (dx, dy, dyaw).
Eigen::Vector3d odometry(double v, double kappa, double dt) {
  const double s = v * dt, yaw = kappa * s;
  if (std::abs(yaw) < 1e-9) return {s, 0, 0};
  return {std::sin(yaw) / kappa, (1 - std::cos(yaw)) / kappa, yaw};
}

// p, in the car frame at the start of `motion`, seen from its end.
Vec2 after(const Vec2& p, const Eigen::Vector3d& motion) {
  const Vec2 q = p - motion.head<2>();
  const double c = std::cos(motion.z()), s = std::sin(motion.z());
  return {c * q.x() + s * q.y(), -s * q.x() + c * q.y()};
}

struct Controller {
  double speed = 1.0, kappa = 0;  // the commands in force
  Vec2 target{kLookahead, 0};      // in the car frame
  std::vector<Vec2> clusters;      // of the last frame, car frame at its end

  // Returns cluster centroids (car frame at the frame's end).
  std::vector<Vec2> cluster(const std::vector<LidarPoint>& points, double window) const {
    std::map<std::pair<int, int>, std::vector<Vec2>> cells;
    for (const LidarPoint& p : points) {
      const double z = p.z + kLidarHeight;  // above the ground under the car
      const double r = std::hypot(p.x, p.y);
      // Ground (and its range noise) stays below 10 cm; fog's soft returns are weak.
      if (z < 0.10 || z > 0.45 || r > 7 || r < 0.3 || p.intensity < kMinIntensity) continue;
      // The point was measured at p.time; move it to the end of the scan.
      const Vec2 at(p.x + kLidarForward, p.y);
      const Vec2 q = after(at, odometry(speed, kappa, window - p.time));
      cells[{int(std::floor(q.x() / 0.25)), int(std::floor(q.y() / 0.25))}].push_back(q);
    }
    std::vector<Vec2> out;
    std::set<std::pair<int, int>> seen;
    for (const auto& [cell, _] : cells) {
      if (seen.count(cell)) continue;
      std::vector<std::pair<int, int>> stack = {cell};
      seen.insert(cell);
      Vec2 sum(0, 0);
      size_t count = 0;
      while (!stack.empty()) {
        const auto c = stack.back();
        stack.pop_back();
        for (const Vec2& q : cells.at(c)) sum += q, ++count;
        for (int dx = -1; dx <= 1; ++dx)
          for (int dy = -1; dy <= 1; ++dy) {
            const std::pair<int, int> n{c.first + dx, c.second + dy};
            if (cells.count(n) && !seen.count(n)) seen.insert(n), stack.push_back(n);
          }
      }
      if (count >= 3) out.push_back(sum / double(count));  // lone points are noise
    }
    return out;
  }

  // The point at arc length s of the arc of curvature k from the car.
  static Vec2 on_arc(double k, double s) {
    if (std::abs(k) < 1e-9) return {s, 0};
    return {std::sin(k * s) / k, (1 - std::cos(k * s)) / k};
  }

  // A new lidar frame: clusters, the clearest arc, the centre points, the target.
  void on_frame(const Frame& frame) {
    clusters = cluster(lidar_points(frame), frame.end - frame.start);
    const double k_max = std::tan(kMaxSteer) / kWheelbase;
    double best_k = kappa, best_clearance = -INFINITY;
    for (int i = -40; i <= 40; ++i) {
      const double k = k_max * i / 40.0;
      double clearance = INFINITY;
      for (double s = 0.2; s <= 2.5; s += 0.1)
        for (const Vec2& c : clusters) clearance = std::min(clearance, (on_arc(k, s) - c).norm());
      clearance -= 0.02 * std::abs(k - kappa);  // among equals, the smoother
      if (clearance > best_clearance) best_clearance = clearance, best_k = k;
    }
    // Sides against that arc, and centre points of left-right pairs.
    std::vector<std::pair<double, Vec2>> left, right;  // (arc length, position)
    for (const Vec2& c : clusters) {
      if (c.x() < -0.2) continue;
      double s_best = 0, d_best = INFINITY;
      for (double s = 0; s <= 6; s += 0.05) {
        const double d = (on_arc(best_k, s) - c).norm();
        if (d < d_best) d_best = d, s_best = s;
      }
      const Vec2 a = on_arc(best_k, s_best), tangent = (on_arc(best_k, s_best + 0.01) - a) / 0.01;
      const double side = tangent.x() * (c.y() - a.y()) - tangent.y() * (c.x() - a.x());
      (side > 0 ? left : right).push_back({s_best, c});
    }
    std::vector<Vec2> centre;
    for (const auto& [s, l] : left) {
      const std::pair<double, Vec2>* pair = nullptr;
      for (const auto& r : right)
        if (std::abs(r.first - s) < 1.5 && (!pair || (r.second - l).norm() < (pair->second - l).norm())) pair = &r;
      if (pair && (pair->second - l).norm() < 1.6 * kWidth) centre.push_back(0.5 * (l + pair->second));
    }
    target = on_arc(best_k, kLookahead);
    double nearest = INFINITY;
    for (const Vec2& c : centre)
      if (c.x() > 0.3 && std::abs(c.norm() - kLookahead) < nearest) nearest = std::abs(c.norm() - kLookahead), target = c;
    steer();
  }

  // Pure pursuit to the target; speed from the curvature.
  void steer() {
    const double k_max = std::tan(kMaxSteer) / kWheelbase;
    kappa = std::clamp(2 * target.y() / std::max(target.squaredNorm(), 0.25), -k_max, k_max);
    speed = std::min(kMaxSpeed, std::sqrt(kLateralAccel / std::max(std::abs(kappa), 1e-3)));
  }

  // Time passes without a frame: the target moves back as the car moves on.
  void advance(double dt) {
    target = after(target, odometry(speed, kappa, dt));
    if (target.x() < 0.5) target = {kLookahead, 0};
    steer();
  }
};

// ---- evaluation ------------------------------------------------------------

// Clearance between the car's rectangle (rear axle at `pose`) and a cone.
double clearance(const Pose& pose, const Vec2& cone) {
  const Eigen::Vector3d local = pose.orientation.inverse() * (Eigen::Vector3d(cone.x(), cone.y(), 0) - pose.position);
  const double dx = std::max({-0.5 * (kCarLength - kWheelbase) - local.x(), local.x() - (kWheelbase + 0.5 * (kCarLength - kWheelbase)), 0.0});
  const double dy = std::max(std::abs(local.y()) - 0.5 * kCarWidth, 0.0);
  return std::hypot(dx, dy) - kConeRadius;
}

// Height colours (blue low .. red high) of a top-down point cloud image.
std::vector<uint8_t> cloud_image(const std::vector<LidarPoint>& points, int size, double half) {
  std::vector<uint8_t> rgb(size_t(size) * size * 3, 20);
  for (const LidarPoint& p : points) {
    const int u = int((half - p.y) / (2 * half) * size), v = int((half - p.x) / (2 * half) * size);
    if (u < 0 || v < 0 || u >= size || v >= size) continue;
    const double h = std::clamp((p.z + kLidarHeight) / 0.6, 0.0, 1.0);
    uint8_t* px = &rgb[(size_t(v) * size + u) * 3];
    px[0] = uint8_t(255 * h), px[1] = uint8_t(255 * (1 - std::abs(2 * h - 1))), px[2] = uint8_t(255 * (1 - h));
  }
  return rgb;
}

std::string plot_format(const char* kind, const Vec2& p) {
  char line[96];
  std::snprintf(line, sizeof line, "%s,%.3f,%.3f\n", kind, p.x(), p.y());
  return line;
}

struct Options {
  std::string out = "out/track_navigation";
  uint64_t seed = 1;
  uint32_t laps = 1, samples = 1;
  double noise = -1, fog = 0;  // noise < 0: the VLP-16 preset's
  bool no_images = false;
};

int run(const Options& o) {
  const fs::path out = o.out;
  fs::create_directories(out);
  const Track track = make_track(o.seed);
  Scene scene;
  build_scene(scene, track, o.seed);
  if (o.fog > 0) {
    Atmosphere a;
    a.fog_visibility = o.fog;
    scene.set_atmosphere(a);
  }
  // Start on the centre line at theta = 0, heading along it (anticlockwise).
  World world;
  const Vec2 start = track.centre[0], ahead = track.centre[1];
  Pose start_pose;
  start_pose.position = {start.x(), start.y(), 0};
  start_pose.orientation = Eigen::AngleAxisd(std::atan2(ahead.y() - start.y(), ahead.x() - start.x()), Eigen::Vector3d::UnitZ());
  const BodyId car = world.add_vehicle(start_pose, BicycleParams{kWheelbase, kMaxSteer});

  DeviceSet devices = DeviceSet::open();
  SensorManager manager(scene, world, devices, {.seed = o.seed});
  LidarParams lp = vlp16();
  lp.sample_radius = uint32_t(std::lround((std::sqrt(double(o.samples)) + 1) / 2));
  if (o.noise >= 0) lp.noise.range = o.noise;
  lp.min_range = 0.3;
  lp.max_range = 30;
  Pose lidar_mount;
  lidar_mount.position = {kLidarForward, 0, kLidarHeight};
  auto lidar = std::make_shared<Lidar>("lidar", Mount{car, lidar_mount},
                                       SensorTiming{.rate = kVelodyneRate, .lag = 0.02, .window = 0.1}, lp);
  manager.add_sensor(lidar);
  std::shared_ptr<Camera> first_person, chase;
  if (!o.no_images) {
    CameraParams cp;
    cp.width = 320, cp.height = 180;
    cp.lens.hfov = 90 * kPi / 180;
    cp.lights.push_back(Light::directional({0.3, 0.2, -1}, {1.6, 1.6, 1.5}));
    cp.ambient = {0.12, 0.12, 0.14};
    Pose eye;
    eye.position = {0.35, 0, 0.2};
    first_person = std::make_shared<Camera>("first_person", Mount{car, eye}, SensorTiming{.rate = 1}, cp);
    first_person->add_filter(std::make_shared<Grayscale>());
    Pose behind;
    behind.position = {-1.8, 0, 1.1};
    behind.orientation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitY());
    chase = std::make_shared<Camera>("chase", Mount{car, behind}, SensorTiming{.rate = 1}, cp);
    for (auto& c : {first_person, chase}) {
      c->add_filter(std::make_shared<SrgbEncode>());
      c->add_filter(std::make_shared<ToRgba8>());
      manager.add_sensor(c);
      fs::create_directories(out / c->name());
    }
  }
  fs::create_directories(out / "clouds");
  McapRecorder mcap(out / "run.mcap", {.compression = "zstd"});
  mcap.add_sensor(*lidar, "base_link");
  if (first_person) mcap.add_sensor(*first_person, "base_link"), mcap.add_sensor(*chase, "base_link");

  Controller control;
  world.set_vehicle_input(car, control.speed, 0);
  std::vector<Vec2> driven, found;
  double progress = 0, lap_start = 0, min_clear = INFINITY;
  size_t last_index = 0;
  distance_to_centre(track, start, &last_index);
  std::set<size_t> hit;
  bool failed = false, all_good = true;
  uint32_t lap = 1;
  const double limit = 3 * track.length / 1.0;
  std::string cone_lines;
  while (lap <= o.laps && !failed) {
    world.step(kStep);
    manager.update();
    const double t = world.time();
    const Pose pose = world.state(car).pose;
    mcap.record_tf(t, {{"base_link", pose}});
    bool fresh = false;
    while (auto f = lidar->output().pop()) {
      mcap.record(*f);
      control.on_frame(*f);
      fresh = true;
      if (f->sequence % 10 == 0) {
        const auto image = cloud_image(lidar_points(*f), 400, 10);
        char name[32];
        std::snprintf(name, sizeof name, "%06llu.png", static_cast<unsigned long long>(f->sequence));
        write_png(out / "clouds" / name, image, 400, 400, 3);
      }
      // For the plot only: where the clusters are in the world.
      const Eigen::Vector3d yaw_axis = pose.orientation * Eigen::Vector3d::UnitX();
      const double yaw = std::atan2(yaw_axis.y(), yaw_axis.x());
      for (const Vec2& c : control.clusters)
        found.push_back(pose.position.head<2>() + Eigen::Rotation2Dd(yaw) * c);
    }
    for (const auto& cam : {first_person, chase})
      if (cam)
        while (auto f = cam->output().pop()) {
          mcap.record(*f);
          char name[32];
          std::snprintf(name, sizeof name, "%06llu.png", static_cast<unsigned long long>(f->sequence));
          const Channel& rgba = f->channel("rgba8");
          std::vector<uint8_t> rgb;
          for (size_t i = 0; i < size_t(rgba.width) * rgba.height; ++i)
            for (int k = 0; k < 3; ++k) rgb.push_back(rgba.values<uint8_t>()[4 * i + k]);
          write_png(out / cam->name() / name, rgb, rgba.width, rgba.height, 3);
        }
    if (!fresh) control.advance(kStep);
    world.set_vehicle_input(car, control.speed, std::atan(control.kappa * kWheelbase));

    // Evaluation.
    const Vec2 here = pose.position.head<2>();
    if (driven.empty() || (driven.back() - here).norm() > 0.1) driven.push_back(here);
    size_t index = last_index;
    const double off = distance_to_centre(track, here, &index);
    const long n = long(track.centre.size());
    long step = long(index) - long(last_index);
    if (step > n / 2) step -= n;
    if (step < -n / 2) step += n;
    progress += track.length * double(step) / double(n);
    last_index = index;
    for (size_t i = 0; i < track.cones.size(); ++i) {
      const double c = clearance(pose, track.cones[i]);
      min_clear = std::min(min_clear, c);
      if (c < 0) hit.insert(i);
    }
    if (off > 0.5 * kWidth + 1.0 || t - lap_start > limit) failed = true;
    if (progress >= track.length * lap || failed) {
      const bool ok = !failed;
      all_good = all_good && ok && hit.empty();
      std::printf("lap %u seed %llu completed %s min_clearance_m %.2f cones_hit %zu lap_time_s %.1f\n", lap,
                  static_cast<unsigned long long>(o.seed), ok ? "yes" : "no", min_clear, hit.size(), t - lap_start);
      std::fflush(stdout);
      lap_start = t;
      min_clear = INFINITY;
      hit.clear();
      ++lap;
    }
  }
  manager.flush();
  mcap.close();

  // The top-down plot: cones, what the lidar found, the driven path.
  std::string csv = "kind,x,y\n";
  for (const Vec2& c : track.cones) csv += plot_format("cone", c);
  for (size_t i = 0; i < found.size(); i += 3) csv += plot_format("found", found[i]);
  for (const Vec2& p : driven) csv += plot_format("path", p);
  plot::write_file(out / "track.csv", csv);
  plot::write_file(out / "track.gp",
                   "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n  set terminal pngcairo size 800,800\n} else {\n"
                   "  set terminal png size 800,800\n}\nset output 'track.png'\nset datafile separator ','\n"
                   "set size ratio -1\nset key below\nset title 'track " + std::to_string(o.seed) +
                       ": cones, cones the lidar found, the driven path'\n"
                       "plot 'track.csv' using (strcol(1) eq 'cone' ? $2 : 1/0):3 with points pt 7 ps 1.2 lc rgb '#ffb060' title 'cones', "
                       "'' using (strcol(1) eq 'found' ? $2 : 1/0):3 with points pt 7 ps 0.15 lc rgb '#2040c0' title 'clusters the lidar found', "
                       "'' using (strcol(1) eq 'path' ? $2 : 1/0):3 with lines lw 2 lc rgb '#202020' title 'path'\n");
  if (plot::have_gnuplot() && !plot::run_gnuplot(out, "track.gp")) std::fprintf(stderr, "track_navigation: gnuplot failed\n");
  return all_good ? 0 : 3;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  cli::CommandLine cmd("track_navigation",
                       "lidar-only navigation of an unseen closed track (report section 7): a lap line per lap");
  cmd.option("--out", "DIR", "output folder (default out/track_navigation)", &o.out);
  cmd.option("--seed", "N", "the track and every sensor's noise (default 1)", &o.seed, cli::kAnySeed);
  cmd.option("--laps", "L", "laps to drive (default 1)", &o.laps, cli::Range{1u, 100u});
  cmd.option("--lidar-samples", "S", "samples per lidar beam: 1, 9, 25, 49, 81, 121 (default 1)", &o.samples,
             cli::Range{1u, 121u});
  cmd.option("--noise", "X", "lidar range noise, m (sigma; default the VLP-16's 0.03)", &o.noise, cli::Range{0.0, 1.0});
  cmd.option("--fog-mor", "M", "fog of this visibility, m (default 0: clear)", &o.fog, cli::Range{0.0, 1e5});
  cmd.flag("--no-images", "no camera images (faster)", &o.no_images);
  cmd.parse(argc, argv);
  const uint32_t r = uint32_t(std::lround((std::sqrt(double(o.samples)) + 1) / 2));
  if ((2 * r - 1) * (2 * r - 1) != o.samples)
    cmd.fail("--lidar-samples: " + std::to_string(o.samples) + " is not (2r - 1)^2 (1, 9, 25, 49, 81, 121)");
  return cmd.run([&] { return run(o); });
}
