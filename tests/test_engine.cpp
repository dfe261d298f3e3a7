// The sensor manager: timing of frames, pose interpolation, scene updates,
// scheduling, filters, access points, determinism and bad input.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "sensorcl/sensors/radar.hpp"
#include "tests/support.hpp"
#include "tests/timing_check.hpp"

using namespace sensorcl;

namespace {

// std::string(prefix).append(...) rather than "x" + to_string(i): GCC 12 warns
// falsely (-Wrestrict) on the latter.
std::string numbered(const char* prefix, int i) { return std::string(prefix).append(std::to_string(i)); }

// A wall facing -x at x = 20 m, 40 m wide and tall.
Scene wall_scene() {
  Scene scene;
  const MeshId box = scene.add_mesh(make_box({0.5f, 20.0f, 20.0f}), "wall");
  scene.add_instance(box, Eigen::Affine3f(Eigen::Translation3f(20.5f, 0, 0)));
  return scene;
}

std::shared_ptr<DepthCamera> small_camera(const std::string& name, BodyId body, SensorTiming timing,
                                          uint32_t size = 8) {
  DepthCameraParams p;
  p.width = size;
  p.height = size;
  p.hfov = 0.2;
  return std::make_shared<DepthCamera>(name, Mount{body, Pose{}}, timing, p);
}

float centre_range(const Frame& f) {
  const Channel* c = f.find("range");
  REQUIRE(c != nullptr);
  return c->at(c->width / 2, c->height / 2);
}

// Range seen by that pixel of small_camera (8 px, hfov 0.2) when the wall is
// `d` metres ahead: its ray is half a pixel off the axis in u and v.
double centre_expected(double d) {
  const double f = 4.0 / std::tan(0.1), a = 0.5 / f;
  return d * std::sqrt(1.0 + 2.0 * a * a);
}

// A user's physics (WorldView) with one body at rest and a clock the test sets.
struct ClockWorld : WorldView {
  double t = 0;
  double time() const override { return t; }
  size_t body_count() const override { return 1; }
  bool has_body(BodyId b) const override { return b == 0; }
  BodyState state(BodyId) const override { return {}; }
  Eigen::Vector3d gravity() const override { return {0, 0, -9.81}; }
};

// Runs the world for `seconds` in steps of dt, updating the manager each step.
void run(World& world, SensorManager& manager, double seconds, double dt) {
  const int steps = static_cast<int>(std::round(seconds / dt));
  for (int i = 0; i < steps; ++i) {
    world.step(dt);
    manager.update();
  }
}

class ScaleFilter : public HostFilter {
public:
  explicit ScaleFilter(float s) : s_(s) {}
  std::string name() const override { return "scale"; }
  void apply(Frame& frame, const FilterContext&) override {
    for (auto& c : frame.channels)
      for (float& v : c.floats()) v *= s_;
  }

private:
  float s_;
};

// A device filter without a kernel of its own: overwrites the first element.
class MarkFirstPixel : public DeviceFilter {
public:
  std::string name() const override { return "mark"; }
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override {
    const float mark = -1.0f;
    ctx.device->queue().enqueueFillBuffer(frame.channels.at(0).buffer, mark, 0, sizeof(float));
  }
};

class FailingSensor : public RayTracedSensor {
public:
  using RayTracedSensor::RayTracedSensor;
  uint64_t rays_per_frame() const override { return 1; }
  void generate(DeviceFrame& out, const RenderContext& ctx) override {
    if (ctx.frame >= 2) throw Error("simulated kernel failure", name());
    DeviceChannel c{"x", 1, 1, 1, cl::Buffer(ctx.device->context(), CL_MEM_READ_WRITE, sizeof(float))};
    ctx.device->queue().enqueueFillBuffer(c.buffer, float(ctx.frame), 0, sizeof(float));
    out.channels.push_back(c);
  }
};

}  // namespace

TEST_CASE("engine: a frame becomes readable exactly at start + window + lag") {
  const Frame f = test::check_timing_rule(wall_scene(), [](BodyId body, SensorTiming timing) {
    return small_camera("cam", body, timing);
  });
  CHECK(centre_range(f) == doctest::Approx(centre_expected(20.0)).epsilon(1e-5));
}

TEST_CASE("lidar: a frame becomes readable exactly at start + window + lag") {
  test::check_timing_rule(wall_scene(), [](BodyId body, SensorTiming timing) {
    return std::make_shared<Lidar>("lidar", Mount{body, Pose{}}, timing, vlp16());
  });
}

TEST_CASE("engine: a body at constant velocity is seen at its interpolated pose, whatever the step") {
  Scene scene = wall_scene();
  std::vector<std::vector<float>> ranges;
  for (double dt : {0.03, 0.007, 0.1}) {
    World world;
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{2.0, 0, 0}, {0, 0, 0}});
    auto cam = small_camera("cam", body, {.rate = 10});
    SensorManager manager(scene, world, test::devices());
    manager.add_sensor(cam);
    run(world, manager, 0.9, dt);
    manager.flush();
    std::vector<float> r;
    while (auto f = cam->output().pop()) {
      const double x = 2.0 * f->start;
      CHECK(centre_range(*f) == doctest::Approx(centre_expected(20.0 - x)).epsilon(1e-5));
      r.push_back(centre_range(*f));
    }
    CHECK(r.size() >= 9);
    r.resize(9);
    ranges.push_back(r);
  }
  for (size_t i = 1; i < ranges.size(); ++i)
    for (size_t k = 0; k < 9; ++k) CHECK(ranges[i][k] == doctest::Approx(ranges[0][k]).epsilon(1e-6));
}

TEST_CASE("engine: an instance attached to a body moves with it") {
  Scene scene = wall_scene();
  World world;
  const BodyId sensor_body = world.add_kinematic(Pose{}, ConstantVelocity{});
  const BodyId wall_body = world.add_kinematic(Pose{}, ConstantVelocity{{5.0, 0, 0}, {0, 0, 0}});
  auto cam = small_camera("cam", sensor_body, {.rate = 5});
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(cam);
  Pose offset;
  offset.position = {20.5, 0, 0};
  // The wall's instance transform becomes body pose x offset.
  manager.attach_instance(0, wall_body, offset);
  run(world, manager, 1.0, 0.01);
  manager.flush();
  int n = 0;
  while (auto f = cam->output().pop()) {
    CHECK(centre_range(*f) == doctest::Approx(centre_expected(20.0 + 5.0 * f->start)).epsilon(1e-5));
    ++n;
  }
  CHECK(n == 6);
}

TEST_CASE("engine: scene updates per device equal the distinct frame-start times of its groups") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{1.0, 0, 0}, {0, 0, 0}});
  const BodyId wall = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices());
  manager.attach_instance(0, wall, Pose{Eigen::Vector3d(20.5, 0, 0), Eigen::Quaterniond::Identity()});
  manager.add_sensor(small_camera("a", body, {.rate = 10}));
  manager.add_sensor(small_camera("b", body, {.rate = 10}));
  manager.add_sensor(small_camera("c", body, {.rate = 5}));
  manager.add_sensor(small_camera("d", body, {.rate = 4, .offset = 0.01}));
  run(world, manager, 1.0, 0.01);
  manager.flush();
  CHECK(manager.plan().device_updates_per_second[0] == doctest::Approx(14));  // 10 + 4 distinct starts/s
  // Frame starts in [0, 1]: 10 Hz -> 11 (0, 0.1, ..., 1.0), 5 Hz adds none,
  // 4 Hz at offset 0.01 -> 4 (0.01, 0.26, 0.51, 0.76).
  const auto rep = manager.report();
  uint64_t updates = 0, frames = 0;
  for (const auto& r : rep) {
    updates += r.scene_updates;
    frames += r.frames_rendered;
  }
  CHECK(frames == 11 + 11 + 6 + 4);
  CHECK(updates == 11 + 4);
}

TEST_CASE("engine: a scene with nothing attached to a body is uploaded once per device") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{1.0, 0, 0}, {0, 0, 0}});
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(small_camera("a", body, {.rate = 10}));
  manager.add_sensor(small_camera("b", body, {.rate = 7}));
  run(world, manager, 1.0, 0.01);
  manager.flush();
  uint64_t updates = 0;
  for (const auto& r : manager.report()) updates += r.scene_updates;
  CHECK(updates == 1);
  CHECK(manager.sensor(0).output().delivered() == 11);
}

TEST_CASE("engine: filters run in order, taps see the earlier stage, history can be bounded") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  auto cam = small_camera("cam", body, {.rate = 10});
  cam->add_filter(std::make_shared<MarkFirstPixel>());
  auto raw = cam->add_access_point("raw");
  cam->add_filter(std::make_shared<ScaleFilter>(2.0f));
  CHECK_THROWS_AS(cam->add_filter(std::make_shared<MarkFirstPixel>()), Error);  // device after host
  std::vector<uint64_t> seen;
  cam->output().on_frame([&](const Frame& f) { seen.push_back(f.sequence); });
  raw->set_history(2);
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(cam);
  run(world, manager, 0.5, 0.01);
  CHECK(seen == std::vector<uint64_t>{0, 1, 2, 3, 4, 5});
  CHECK(raw->pending() == 2);
  const Frame r = *raw->newest();
  const Frame out = *cam->output().newest();
  CHECK(r.sequence == out.sequence);
  CHECK(r.channels[0].floats()[0] == -1.0f);
  CHECK(out.channels[0].floats()[0] == -2.0f);
  CHECK(centre_range(out) == doctest::Approx(2.0f * centre_range(r)));
  CHECK(cam->output().pending() == 6);  // unbounded: nothing lost
}

TEST_CASE("engine: an access point that does not retain frames still counts them and calls back") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  auto cam = small_camera("cam", body, {.rate = 10});
  std::vector<uint64_t> seen;
  float range = 0;
  cam->output().on_frame([&](const Frame& f) {
    seen.push_back(f.sequence);
    range = centre_range(f);
  });
  cam->output().set_history(1);
  cam->output().set_retain(false);
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(cam);
  run(world, manager, 0.5, 0.01);
  CHECK(seen == std::vector<uint64_t>{0, 1, 2, 3, 4, 5});
  CHECK(range == doctest::Approx(centre_expected(20.0)));
  CHECK(cam->output().pending() == 0);
  CHECK_FALSE(cam->output().newest().has_value());
  CHECK_FALSE(cam->output().pop().has_value());
  // Retention back on: the next frame is kept again (history 1).
  cam->output().set_retain(true);
  for (int i = 0; i < 15; ++i) {  // to t = 0.65 s: frame 6 (t = 0.6 s) only
    world.step(0.01);
    manager.update();
  }
  manager.flush();
  CHECK(cam->output().delivered() == 7);
  REQUIRE(cam->output().newest().has_value());
  CHECK(cam->output().newest()->sequence == 6);
  CHECK(cam->output().pending() == 1);
}

TEST_CASE("engine: a failing frame throws sensorcl::Error, earlier frames are delivered, nothing hangs") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  auto bad = std::make_shared<FailingSensor>("flaky", Mount{body, Pose{}}, SensorTiming{.rate = 10});
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(bad);
  bool threw = false;
  for (int i = 0; i < 40 && !threw; ++i) {
    world.step(0.01);
    try {
      manager.update();
    } catch (const Error& e) {
      threw = true;
      CHECK(std::string(e.what()).find("simulated kernel failure") != std::string::npos);
    }
  }
  CHECK(threw);
  CHECK(bad->output().delivered() == 2);
  CHECK(bad->output().pop()->channels[0].floats()[0] == 0.0f);
}

TEST_CASE("engine: destroying the manager with frames in flight does not hang") {
  Scene scene;
  build_reference_scene(scene, 1);
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  std::vector<std::shared_ptr<DepthCamera>> cams;
  for (int i = 0; i < 4; ++i) cams.push_back(small_camera(numbered("c", i), body, {.rate = 50, .lag = 0.5}, 128));
  {
    SensorManager manager(scene, world, test::devices());
    for (auto& c : cams) manager.add_sensor(c);
    run(world, manager, 0.3, 0.01);  // lag 0.5: nothing is due yet, 15 frames each are queued
    for (auto& c : cams) REQUIRE(c->output().delivered() == 0);
  }
  // The abandoned frames were never delivered, and the sensors are free
  // again: a new manager renders them from where it starts.
  SensorManager next(scene, world, test::devices());
  for (auto& c : cams) next.add_sensor(c);
  run(world, next, 0.6, 0.01);
  for (auto& c : cams) {
    CHECK(c->output().delivered() == 6);  // frames of t = 0.3 .. 0.4 s, due by 0.9 s
    CHECK(c->output().newest()->start == doctest::Approx(0.4));
  }
}

TEST_CASE("engine: bad sensors, bodies and times are rejected with sensorcl::Error") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices());
  CHECK_THROWS_AS(manager.add_sensor(small_camera("r", body, {.rate = 0})), Error);
  CHECK_THROWS_AS(manager.add_sensor(small_camera("r", body, {.rate = -5})), Error);
  CHECK_THROWS_AS(manager.add_sensor(small_camera("l", body, {.rate = 10, .lag = -0.1})), Error);
  CHECK_THROWS_AS(manager.add_sensor(small_camera("w", body, {.rate = 10, .window = 0.2})), Error);
  CHECK_THROWS_AS(manager.add_sensor(small_camera("b", 42, {.rate = 10})), Error);
  CHECK_THROWS_AS(manager.attach_instance(7, body), Error);
  CHECK_THROWS_AS(manager.add_sensor(std::make_shared<DepthCamera>("fov", Mount{body, Pose{}}, SensorTiming{},
                                                                   DepthCameraParams{8, 8, 3.5, 10})),
                  Error);
  manager.add_sensor(small_camera("ok", body, {.rate = 10}));
  world.step(0.01);
  manager.update();
  CHECK_THROWS_AS(manager.add_sensor(small_camera("late", body, {.rate = 10})), Error);

  // A user's physics whose clock goes backwards (a log replayed wrongly).
  ClockWorld rewinding;
  SensorManager m2(scene, rewinding, test::devices());
  m2.add_sensor(small_camera("cam", 0, {.rate = 10}));
  rewinding.t = 0.5;
  m2.update();
  CHECK(m2.sensor(0).output().delivered() == 6);
  rewinding.t = 0.25;
  CHECK_THROWS_AS(m2.update(), Error);
  rewinding.t = 0.6;
  m2.update();  // the manager carries on after the error
  CHECK(m2.sensor(0).output().delivered() == 7);
}

TEST_CASE("engine: a clock that jumps is rejected with an Error, frames already made are kept, memory stays bounded") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices(), {.seed = 1, .max_frames_per_update = 50});
  auto cam = small_camera("cam", body, {.rate = 30});
  manager.add_sensor(cam);
  run(world, manager, 0.5, 0.01);
  manager.flush();
  const uint64_t before = cam->output().delivered();
  CHECK(before == 16);  // frames of 0 .. 0.5 s
  world.step(1e9);      // 3e10 frames due at 30 Hz
  CHECK_THROWS_WITH_AS(manager.update(), doctest::Contains("clock jumped"), Error);
  CHECK_THROWS_WITH_AS(manager.update(), doctest::Contains("max_frames_per_update = 50"), Error);
  CHECK(cam->output().delivered() == before);

  // A user's clock that jumps and comes back: the manager carries on.
  ClockWorld jumping;
  SensorManager m2(scene, jumping, test::devices(), {.seed = 1, .max_frames_per_update = 20});
  auto c2 = small_camera("cam", 0, {.rate = 10});
  m2.add_sensor(c2);
  jumping.t = 1.9;  // 20 frames due: at the bound
  m2.update();
  CHECK(c2->output().delivered() == 20);
  jumping.t = 4.1;  // 22 frames due
  CHECK_THROWS_AS(m2.update(), Error);
  jumping.t = 2.0;
  m2.update();
  CHECK(c2->output().delivered() == 21);
  CHECK_THROWS_AS(SensorManager(scene, jumping, test::devices(), {.max_frames_per_update = 0}), Error);
}

TEST_CASE("engine: a sensor added twice, to two managers or under a taken name is rejected") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices());
  auto cam = small_camera("front", body, {.rate = 10});
  CHECK(manager.add_sensor(cam) == 0);
  CHECK(manager.add_sensor(small_camera("rear", body, {.rate = 10})) == 1);
  CHECK_THROWS_WITH_AS(manager.add_sensor(cam), doctest::Contains("added twice"), Error);
  CHECK_THROWS_WITH_AS(manager.add_sensor(small_camera("front", body, {.rate = 10})),
                       doctest::Contains("same name"), Error);
  CHECK_THROWS_AS(manager.add_sensor(small_camera("", body, {.rate = 10})), Error);
  CHECK(manager.sensor_count() == 2);
  CHECK(cam->id() == 0);
  SensorManager other(scene, world, test::devices());
  CHECK_THROWS_WITH_AS(other.add_sensor(cam), doctest::Contains("another manager"), Error);
}

namespace {
// The IMU noise of one manager named `name` (seed 5) with a noisy IMU
// named `sensor`, after `others` noiseless sensors added before it.
std::vector<double> imu_readings(const std::string& name, const std::string& sensor, int others = 0) {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{1, 0, 0}, {0, 0, 0.1}});
  SensorManager manager(scene, world, test::devices(), {.seed = 5, .name = name});
  for (int i = 0; i < others; ++i)
    manager.add_sensor(std::make_shared<Imu>(numbered("quiet", i), Mount{body, Pose{}}, SensorTiming{.rate = 100}));
  ImuParams p;
  p.accel.noise.noise_stddev = {0.1, 0.1, 0.1};
  p.gyro.noise.noise_stddev = {0.01, 0.01, 0.01};
  p.gyro.noise.random_walk_stddev = {0.01, 0.01, 0.01};
  p.gyro.noise.random_walk_time = 1;
  auto imu = std::make_shared<Imu>(sensor, Mount{body, Pose{}}, SensorTiming{.rate = 100}, p);
  manager.add_sensor(imu);
  run(world, manager, 5.0, 0.01);
  manager.flush();
  std::vector<double> noise;  // reading - truth
  while (auto f = imu->output().pop())
    for (const char* q : {"accel", "gyro"}) {
      const Channel *read = f->find(q), *truth = f->find(std::string(q) + "_true");
      REQUIRE((read && truth));
      for (size_t i = 0; i < read->floats().size(); ++i) noise.push_back(double(read->floats()[i]) - truth->floats()[i]);
    }
  return noise;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double ma = 0, mb = 0;
  for (size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
  ma /= double(a.size()), mb /= double(b.size());
  double ab = 0, aa = 0, bb = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ab += (a[i] - ma) * (b[i] - mb);
    aa += (a[i] - ma) * (a[i] - ma);
    bb += (b[i] - mb) * (b[i] - mb);
  }
  return ab / std::sqrt(aa * bb);
}
}  // namespace

TEST_CASE("engine: noise follows the names of manager and sensor, not the order sensors were added") {
  const auto car1 = imu_readings("car 1", "imu");
  REQUIRE(car1.size() == 6 * 501);  // frames at 0, 0.01, ... 5 s
  // The same names and seed: the same bytes, whatever else the rig holds.
  CHECK(imu_readings("car 1", "imu") == car1);
  CHECK(imu_readings("car 1", "imu", 2) == car1);
  // Another vehicle with the same seed: independent noise. 3006 values of
  // independent noise: |r| ~ 1 / sqrt(3006) = 0.018; 0.1 is 5.5 sigma.
  const auto car2 = imu_readings("car 2", "imu");
  CHECK(car2 != car1);
  CHECK(std::abs(correlation(car1, car2)) < 0.1);
  CHECK(std::abs(correlation(car1, imu_readings("car 1", "imu 2"))) < 0.1);
}

TEST_CASE("engine: adding a camera before the lidar leaves the lidar's bytes unchanged") {
  auto lidar_bytes = [](bool with_camera) {
    Scene scene;
    build_reference_scene(scene, 3);
    World world;
    Pose start;
    start.position = {0, 0, 2.0};
    const BodyId car = world.add_kinematic(start, ConstantVelocity{{5, 0, 0}, {0, 0, 0.2}});
    SensorManager manager(scene, world, test::devices(), {.seed = 9});
    if (with_camera) manager.add_sensor(small_camera("hood", car, {.rate = 30}, 16));
    LidarParams lp = vlp16();
    lp.columns = 200;
    lp.noise = {0.03, 0.01, 1e-3, 1e-3};
    auto lidar = std::make_shared<Lidar>("roof", Mount{car, Pose{}}, SensorTiming{.rate = 10, .window = 0.05}, lp);
    manager.add_sensor(lidar);
    run(world, manager, 0.3, 0.01);
    manager.flush();
    std::vector<unsigned char> all;
    while (auto f = lidar->output().pop())
      for (const auto& ch : f->channels) {
        const auto* bytes = static_cast<const unsigned char*>(ch.data());
        all.insert(all.end(), bytes, bytes + ch.byte_size());
      }
    return all;
  };
  const auto alone = lidar_bytes(false);
  REQUIRE(alone.size() > 1000);
  const auto beside = lidar_bytes(true);
  CHECK(beside == alone);
}

// The message of the sensorcl::Error that f throws ("" if none).
template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST_CASE("engine: a NaN or zero-quaternion mount is an Error naming the sensor") {
  Scene scene = wall_scene();
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices());
  Pose nan_mount;
  nan_mount.position.x() = std::nan("");
  Pose zero_mount;
  zero_mount.orientation.coeffs().setZero();
  const auto add = [&](const char* name, const Pose& mount) {
    DepthCameraParams p{8, 8, 0.2, 100};
    return error_message([&] {
      manager.add_sensor(std::make_shared<DepthCamera>(name, Mount{body, mount}, SensorTiming{}, p));
    });
  };
  const std::string nan_error = add("nan_cam", nan_mount), zero_error = add("zero_cam", zero_mount);
  CHECK(nan_error.find("sensor 'nan_cam' mount") != std::string::npos);
  CHECK(nan_error.find("position is not finite") != std::string::npos);
  CHECK(zero_error.find("sensor 'zero_cam' mount") != std::string::npos);
  CHECK(zero_error.find("non-zero quaternion") != std::string::npos);
  CHECK(manager.sensor_count() == 0);
}

TEST_CASE("engine: a NaN position or zero quaternion from a WorldView is an Error naming the body at update()") {
  Scene scene = wall_scene();
  // A user's physics that hands out a broken state from time `bad_from` on.
  struct FaultyWorld : ClockWorld {
    double bad_from = INFINITY;
    BodyState broken;
    BodyState state(BodyId) const override { return t >= bad_from ? broken : BodyState{}; }
  };
  BodyState nan_position, zero_rotation;
  nan_position.pose.position.y() = std::nan("");
  zero_rotation.pose.orientation.coeffs().setZero();
  for (const BodyState& broken : {nan_position, zero_rotation}) {
    FaultyWorld world;
    world.broken = broken;
    world.bad_from = 0.55;
    SensorManager manager(scene, world, test::devices());
    manager.add_sensor(small_camera("cam", 0, {.rate = 10}));
    world.t = 0.5;
    manager.update();
    CHECK(manager.sensor(0).output().delivered() == 6);  // produced before the fault: delivered
    world.t = 0.6;
    const std::string message = error_message([&] { manager.update(); });
    CHECK(message.find("body 0") != std::string::npos);
    CHECK((message.find("position is not finite") != std::string::npos ||
           message.find("non-zero quaternion") != std::string::npos));
    CHECK(manager.sensor(0).output().delivered() == 6);
    // The manager is destroyed here, after the error, without hanging.
  }
  // Broken from the start: the creation-time state is refused at the first update().
  FaultyWorld world;
  world.broken = nan_position;
  world.bad_from = 0;
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(small_camera("cam", 0, {.rate = 10}));
  world.t = 0.1;
  CHECK(error_message([&] { manager.update(); }).find("body 0") != std::string::npos);
}

TEST_CASE("engine: the scheduler groups by rate, balances by cost and splits large groups") {
  auto load = [](SensorId id, double rate, double rays, double offset = 0) {
    return SensorLoad{id, rate, offset, rays};
  };
  SUBCASE("one device takes everything") {
    const Plan p = make_plan({load(0, 10, 1000), load(1, 30, 500), load(2, 10, 1000)}, 1);
    CHECK(p.groups.size() == 2);
    CHECK(p.device_cost[0] == doctest::Approx(10 * 1000 * 2 + 30 * 500));
    CHECK(p.device_updates_per_second[0] == doctest::Approx(30));  // every 10 Hz start is a 30 Hz start
  }
  SUBCASE("more groups than devices: balanced within the largest group") {
    std::vector<SensorLoad> s;
    for (SensorId i = 0; i < 6; ++i) s.push_back(load(i, 5.0 + i, 1000));
    const Plan p = make_plan(s, 2);
    CHECK(p.groups.size() == 6);
    const double hi = std::max(p.device_cost[0], p.device_cost[1]);
    const double lo = std::min(p.device_cost[0], p.device_cost[1]);
    CHECK(hi - lo <= 10000 + 1e-9);  // at most one group's cost apart
  }
  SUBCASE("more devices than groups: a large group is split across devices") {
    std::vector<SensorLoad> s;
    for (SensorId i = 0; i < 8; ++i) s.push_back(load(i, 10, 1000));
    const Plan p = make_plan(s, 4);
    CHECK(p.groups.size() == 4);
    for (double c : p.device_cost) CHECK(c == doctest::Approx(20000));
    for (double u : p.device_updates_per_second) CHECK(u == doctest::Approx(10));
    for (SensorId i = 0; i < 8; ++i) CHECK(p.device_of(i) < 4);
  }
  SUBCASE("two rates that each overflow a device are dealt so both devices carry the same") {
    std::vector<SensorLoad> s;
    for (SensorId i = 0; i < 16; ++i) s.push_back(load(i, i < 8 ? 30 : 10, 57600));
    const Plan p = make_plan(s, 2);
    CHECK(p.device_cost[0] == doctest::Approx(p.device_cost[1]));
    for (double u : p.device_updates_per_second) CHECK(u == doctest::Approx(30));
  }
  SUBCASE("a single sensor is never split; extra devices idle") {
    const Plan p = make_plan({load(0, 10, 1000)}, 3);
    CHECK(p.groups.size() == 1);
    CHECK(p.device_cost[1] + p.device_cost[2] == 0);
  }
  SUBCASE("different offsets are different groups") {
    const Plan p = make_plan({load(0, 10, 1000), load(1, 10, 1000, 0.05)}, 1);
    CHECK(p.groups.size() == 2);
    CHECK(p.device_updates_per_second[0] == doctest::Approx(20));
  }
  CHECK_THROWS_AS(make_plan({load(0, 10, 1)}, 0), Error);
}

namespace {
// The bytes of a frame's poses and of every channel, whatever its type.
void append_bytes(std::vector<uint8_t>& out, const Frame& f) {
  for (const Pose* p : {&f.pose_start, &f.pose_end}) {
    const auto* b = reinterpret_cast<const uint8_t*>(p->position.data());
    out.insert(out.end(), b, b + 3 * sizeof(double));
    b = reinterpret_cast<const uint8_t*>(p->orientation.coeffs().data());
    out.insert(out.end(), b, b + 4 * sizeof(double));
  }
  for (const auto& ch : f.channels) {
    const auto* b = static_cast<const uint8_t*>(ch.data());
    out.insert(out.end(), b, b + ch.byte_size());
  }
}

// Every byte of every frame of a rig with moving parts, on `devices` devices.
std::vector<uint8_t> rig_output(size_t devices, uint64_t seed) {
  Scene scene;
  build_reference_scene(scene, 3);
  // Fog and snow: the lidar's soft returns and its flakes (random draws per
  // beam), the camera's airlight. (Rain's radar loss draws nothing.)
  Atmosphere weather;
  weather.fog_visibility = 80;
  weather.snow_rate = 1;
  scene.set_atmosphere(weather);
  World world;
  Pose start;
  start.position = {0, 0, 2.0};
  const BodyId car = world.add_vehicle(start, BicycleParams{});
  world.set_vehicle_input(car, 8.0, 0.2);
  const BodyId drone = world.add_kinematic(Pose{}, ConstantVelocity{{1, 2, 0.5}, {0, 0, 0.3}});
  DeviceSelector sel;
  sel.max_devices = static_cast<unsigned>(devices);
  DeviceSet set = DeviceSet::open(sel);
  REQUIRE(set.size() == devices);
  SensorManager manager(scene, world, set, {.seed = seed});
  manager.attach_instance(5, drone);
  std::vector<std::shared_ptr<DepthCamera>> cams;
  for (int i = 0; i < 6; ++i) {
    Pose mount;
    mount.orientation = Eigen::AngleAxisd(i * M_PI / 3, Eigen::Vector3d::UnitZ());
    DepthCameraParams p{48, 27, 1.4, 150};
    cams.push_back(std::make_shared<DepthCamera>(numbered("cam", i), Mount{car, mount},
                                                 SensorTiming{.rate = i < 3 ? 10.0 : 5.0, .lag = 0.03}, p));
    manager.add_sensor(cams.back());
  }
  // A noisy multi-return lidar with a rolling scan: its noise must not
  // depend on the device either.
  LidarParams lp = vlp16();
  lp.columns = 300;
  lp.sample_radius = 2;
  lp.return_mode = ReturnMode::Dual;
  lp.noise = {0.03, 0.01, 1e-4, 1e-4};
  Pose roof;
  roof.position = {0, 0, 1.8};
  auto lidar = std::make_shared<Lidar>("roof", Mount{car, roof}, SensorTiming{.rate = 10, .window = 0.05}, lp);
  manager.add_sensor(lidar);
  // A shaded camera: uint32 ids and the uint8 image of ToRgba8 besides floats.
  CameraParams cp;
  cp.width = 40, cp.height = 24;
  auto shaded = std::make_shared<Camera>("shaded", Mount{car, roof}, SensorTiming{.rate = 10, .window = 0.02}, cp);
  shaded->add_filter(std::make_shared<PixelDependentNoise>(0.03, 0.006));
  shaded->add_filter(std::make_shared<SrgbEncode>());
  shaded->add_filter(std::make_shared<ToRgba8>());
  manager.add_sensor(shaded);
  // A noisy radar on the moving car: Doppler and detections too.
  RadarParams rp;
  rp.max_range = 60;
  rp.rays_per_bin = 4;
  rp.noise = {0.1, 1e-3, 1e-3, 0.05, 0.5};
  rp.raw_returns = true;
  auto radar = std::make_shared<Radar>("radar", Mount{car, roof}, SensorTiming{.rate = 14}, rp);
  manager.add_sensor(radar);
  run(world, manager, 0.6, 0.01);
  manager.flush();
  std::vector<uint8_t> all;
  std::vector<AccessPoint*> outputs;
  for (auto& c : cams) outputs.push_back(&c->output());
  outputs.push_back(&lidar->output());
  outputs.push_back(&shaded->output());
  outputs.push_back(&radar->output());
  for (AccessPoint* out : outputs)
    while (auto f = out->pop()) append_bytes(all, *f);
  return all;
}
}  // namespace

TEST_SUITE("multi-device") {
  TEST_CASE("engine: device-count sweep - 1, 2, 3 and 4 devices give byte-identical outputs") {
    const auto one = rig_output(1, 7);
    REQUIRE(!one.empty());
    for (size_t d = 2; d <= 4; ++d) {
      CAPTURE(d);
      const auto many = rig_output(d, 7);
      REQUIRE(many.size() == one.size());
      CHECK(std::memcmp(one.data(), many.data(), one.size()) == 0);
    }
  }

  TEST_CASE("engine: groups really run on their own devices") {
    Scene scene = wall_scene();
    World world;
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
    DeviceSet& set = test::devices();
    REQUIRE(set.size() >= 3);
    SensorManager manager(scene, world, set);
    for (int i = 0; i < 3; ++i) manager.add_sensor(small_camera(numbered("c", i), body, {.rate = 10.0 + i}, 32));
    run(world, manager, 0.5, 0.01);
    manager.flush();
    const auto rep = manager.report();
    for (size_t d = 0; d < 3; ++d) {
      CAPTURE(d);
      CHECK(rep[d].frames_rendered > 0);
      CHECK(set[d].stats().count("depth camera") == 1);  // launched on this device's own queue
    }
    MESSAGE(manager.plan().describe());
  }
}

TEST_CASE("manager: a callback that throws loses no frame of the other access points; chains fix at start") {
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  auto imu = std::make_shared<Imu>("imu", Mount{body, {}}, SensorTiming{.rate = 100});
  auto raw = imu->add_access_point("raw");
  raw->on_frame([](const Frame& f) {
    if (f.sequence == 2) throw Error("controller gave up", "test callback");
  });
  Scene scene;
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(imu);
  manager.update();
  CHECK_THROWS_AS(imu->add_filter(std::make_shared<ScaleFilter>(2.0f)), Error);
  CHECK_THROWS_AS(imu->add_access_point("late"), Error);
  bool thrown = false;
  for (int i = 0; i < 5; ++i) {
    world.step(0.01);
    try {
      manager.update();
    } catch (const Error& e) {
      CHECK(e.reason() == "controller gave up");
      thrown = true;
    }
  }
  CHECK(thrown);
  // Frame 2 reached both access points, the one whose callback threw and the output.
  CHECK(raw->delivered() == 6);
  for (uint64_t k = 0; k < 6; ++k) {
    const auto f = imu->output().pop_shared();
    REQUIRE(f);
    CHECK(f->sequence == k);
  }
}
