// Frames carry their sensor's world pose (engine/frame.hpp): lidar points and
// depth pixels put into the world by the frame's own pose_start / pose_end -
// per column by Frame::pose_at for the rolling lidar - land on the walls of a
// closed room whose planes are known, for a parked and for a driving vehicle.
// Nothing here re-composes body and mount poses: that is what the frame
// spares its users. The pixel and point models are the documented ones
// (sensors/depth_camera.hpp, sensors/lens.hpp ray_direction, sensors/lidar.hpp).
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/lens.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "tests/support.hpp"
#include "tests/timing_check.hpp"

using namespace sensorcl;

namespace {

// Inner faces of the room: x = +-kX, y = +-kY, z = kFloor and z = kCeiling.
constexpr double kX = 15, kY = 10, kFloor = -0.2, kCeiling = 5;
constexpr double kOnWall = 1e-3;  // m: float ranges and poses of a 30 m room

// Slabs 0.2 m thick whose inner faces are the room's planes, 1 m past its edges.
void build_room(Scene& scene) {
  const auto slab = [&](Eigen::Vector3f half, Eigen::Vector3f centre) {
    scene.add_instance(scene.add_mesh(make_box(half), "wall"), Eigen::Affine3f(Eigen::Translation3f(centre)));
  };
  const float hx = float(kX) + 1, hy = float(kY) + 1, hz = float(kCeiling - kFloor) / 2 + 1;
  const float cz = float(kCeiling + kFloor) / 2;
  slab({0.1f, hy, hz}, {float(kX) + 0.1f, 0, cz});
  slab({0.1f, hy, hz}, {-float(kX) - 0.1f, 0, cz});
  slab({hx, 0.1f, hz}, {0, float(kY) + 0.1f, cz});
  slab({hx, 0.1f, hz}, {0, -float(kY) - 0.1f, cz});
  slab({hx, hy, 0.1f}, {0, 0, float(kCeiling) + 0.1f});
  slab({hx, hy, 0.1f}, {0, 0, float(kFloor) - 0.1f});
}

// Distance of a world point to the nearest wall plane; +inf outside the room.
double off_wall(const Eigen::Vector3d& p) {
  const double tol = 10 * kOnWall;
  if (std::abs(p.x()) > kX + tol || std::abs(p.y()) > kY + tol || p.z() < kFloor - tol || p.z() > kCeiling + tol)
    return INFINITY;
  return std::min({std::abs(p.x() - kX), std::abs(p.x() + kX), std::abs(p.y() - kY), std::abs(p.y() + kY),
                   std::abs(p.z() - kFloor), std::abs(p.z() - kCeiling)});
}

Eigen::Vector3d to_world(const Pose& sensor_to_world, const Eigen::Vector3d& p) {
  return sensor_to_world.position + sensor_to_world.orientation * p;
}

// The worst distance off the walls, and how many points were checked.
struct Fit {
  double worst = 0;
  size_t points = 0;
  void add(const Eigen::Vector3d& world) {
    worst = std::max(worst, off_wall(world));
    ++points;
  }
};

// Lidar points of `f` in the world: each by the pose of its column's moment,
// f = time offset / window (engine/frame.hpp), or all by `fixed` when given.
Fit lidar_fit(const Frame& f, const Pose* fixed = nullptr) {
  Fit fit;
  const double window = f.end - f.start;
  for (const LidarPoint& p : lidar_points(f)) {
    const Pose pose = fixed ? *fixed : f.pose_at(window > 0 ? p.time / window : 0.0);
    fit.add(to_world(pose, {p.x, p.y, p.z}));
  }
  return fit;
}

// Depth-camera pixels in the world by the documented pinhole model: pixel
// (u, v) looks along (1, -(u + 0.5 - cx) / f, -(v + 0.5 - cy) / f), the range
// along that ray; the scene is seen at the frame's start.
Fit depth_camera_fit(const Frame& f, const DepthCameraParams& p) {
  const Channel& range = f.channel("range");
  const double focal = 0.5 * p.width / std::tan(0.5 * p.hfov), cx = 0.5 * p.width, cy = 0.5 * p.height;
  Fit fit;
  for (uint32_t v = 0; v < range.height; ++v)
    for (uint32_t u = 0; u < range.width; ++u) {
      const double r = range.at<float>(u, v);
      if (!std::isfinite(r)) continue;
      const Eigen::Vector3d dir = Eigen::Vector3d(1, -(u + 0.5 - cx) / focal, -(v + 0.5 - cy) / focal).normalized();
      fit.add(to_world(f.pose_start, r * dir));
    }
  return fit;
}

// Camera "depth" pixels (distance along the ray) by the lens's ray function.
Fit camera_fit(const Frame& f, const CameraParams& p) {
  const Channel& depth = f.channel("depth");
  const LensParams lens = make_lens(p.lens, p.width, p.height);
  Fit fit;
  for (uint32_t v = 0; v < depth.height; ++v)
    for (uint32_t u = 0; u < depth.width; ++u) {
      const double d = depth.at<float>(u, v);
      if (!std::isfinite(d)) continue;
      fit.add(to_world(f.pose_start, d * ray_direction(lens, u + 0.5, v + 0.5)));
    }
  return fit;
}

struct Rig {
  std::shared_ptr<Lidar> lidar;
  std::shared_ptr<DepthCamera> depth;
  std::shared_ptr<Camera> camera;
  DepthCameraParams depth_params{96, 54, 1.6, 100};
  CameraParams camera_params;
};

// A vehicle in the room (parked, or driving a left turn at `speed`) with a
// rolling lidar on the roof and two cameras on mounts turned and offset from
// the body, run for `seconds`.
Rig drive(double speed, double seconds) {
  Scene scene;
  build_room(scene);
  World world;
  Pose start;
  start.position = {-4, -3, 0};
  start.orientation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  const BodyId car = world.add_vehicle(start, BicycleParams{});
  if (speed > 0) world.set_vehicle_input(car, speed, 0.35);
  SensorManager manager(scene, world, test::devices(), {.seed = 5});
  Rig rig;
  LidarParams lp;
  lp.columns = 720;
  lp.channels = 16;
  lp.vfov_min = -0.5, lp.vfov_max = 0.3;
  Pose roof;
  roof.position = {0.4, 0.1, 1.8};
  roof.orientation = Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX());
  rig.lidar = std::make_shared<Lidar>("roof", Mount{car, roof}, SensorTiming{.rate = 10, .window = 0.1}, lp);
  Pose front;
  front.position = {1.5, -0.3, 1.2};
  front.orientation = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY());
  rig.depth = std::make_shared<DepthCamera>("front", Mount{car, front}, SensorTiming{.rate = 10}, rig.depth_params);
  rig.camera_params.width = 64, rig.camera_params.height = 40;
  rig.camera_params.lens = LensConfig{LensModel::FovLens, 1.4};
  Pose rear;
  rear.position = {-1.0, 0.4, 1.4};
  rear.orientation = Eigen::AngleAxisd(2.8, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.15, Eigen::Vector3d::UnitY());
  rig.camera = std::make_shared<Camera>("rear", Mount{car, rear}, SensorTiming{.rate = 10}, rig.camera_params);
  manager.add_sensor(rig.lidar);
  manager.add_sensor(rig.depth);
  manager.add_sensor(rig.camera);
  test::run_and_flush(world, manager, seconds, 0.01);
  return rig;
}

}  // namespace

TEST_CASE("frame pose: a parked vehicle's lidar points and camera depth pixels, by the frame's pose, lie on the walls") {
  Rig rig = drive(0.0, 0.25);
  const auto lidar = test::frames_of(*rig.lidar), depth = test::frames_of(*rig.depth), cam = test::frames_of(*rig.camera);
  REQUIRE(lidar.size() >= 2);
  REQUIRE(depth.size() >= 2);
  REQUIRE(cam.size() >= 2);
  for (const Frame& f : lidar) {
    CHECK(f.pose_start.position.isApprox(f.pose_end.position));
    const Fit fit = lidar_fit(f);
    CHECK(fit.points > 720 * 16 * 9 / 10);
    CHECK(fit.worst < kOnWall);
  }
  for (const Frame& f : depth) {
    const Fit fit = depth_camera_fit(f, rig.depth_params);
    CHECK(fit.points == 96 * 54);  // a closed room: every pixel hits
    CHECK(fit.worst < kOnWall);
  }
  for (const Frame& f : cam) {
    const Fit fit = camera_fit(f, rig.camera_params);
    CHECK(fit.points == 64 * 40);
    CHECK(fit.worst < kOnWall);
  }
}

TEST_CASE("frame pose: a driving vehicle's rolling lidar, column by column, and its cameras land on the walls") {
  Rig rig = drive(8.0, 0.65);
  const auto lidar = test::frames_of(*rig.lidar), depth = test::frames_of(*rig.depth), cam = test::frames_of(*rig.camera);
  REQUIRE(lidar.size() >= 5);
  REQUIRE(depth.size() >= 5);
  size_t rolled = 0;
  for (const Frame& f : lidar) {
    CAPTURE(f.sequence);
    const double moved = (f.pose_end.position - f.pose_start.position).norm();
    const double turned = f.pose_end.orientation.angularDistance(f.pose_start.orientation);
    const Fit fit = lidar_fit(f);
    CHECK(fit.points > 720 * 16 * 9 / 10);
    CHECK(fit.worst < kOnWall);
    // Once the car rolls, one pose for the whole scan misses the walls: the
    // per-column rule is what puts the points there.
    if (moved > 0.3 && turned > 0.02) {
      const Fit start_only = lidar_fit(f, &f.pose_start);
      CHECK(start_only.worst > 100 * kOnWall);
      ++rolled;
    }
  }
  CHECK(rolled >= 4);
  const Frame& last = lidar.back();
  CHECK((last.pose_end.position - last.pose_start.position).norm() > 0.3);  // it really drove
  for (const Frame& f : depth) {
    CAPTURE(f.sequence);
    const Fit fit = depth_camera_fit(f, rig.depth_params);
    CHECK(fit.points == 96 * 54);
    CHECK(fit.worst < kOnWall);
  }
  for (const Frame& f : cam) {
    CAPTURE(f.sequence);
    const Fit fit = camera_fit(f, rig.camera_params);
    CHECK(fit.points == 64 * 40);
    CHECK(fit.worst < kOnWall);
  }
  // Frames at different moments have different poses: a stale pose would not fit.
  CHECK((depth.back().pose_start.position - depth.front().pose_start.position).norm() > 2.0);
}
