// Frames and typed channels (engine/frame.hpp): element types and their
// accessors, the device <-> host value rule, Frame::pose_at against an
// independent slerp-free reference, and the metadata the manager fills in
// (sensor name, frame id, stamps, poses) for ray-traced and lockstep sensors.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "sensorcl/engine/channel_transfer.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/frame.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/gps.hpp"
#include "sensorcl/sensors/imu.hpp"
#include "sensorcl/sensors/magnetometer.hpp"
#include "tests/support.hpp"
#include "tests/timing_check.hpp"

using namespace sensorcl;

TEST_CASE("frame: a channel holds one element type; reading it as another throws naming the channel") {
  Channel ids("instance", 3, 2, 1, std::vector<uint32_t>{0, 1, 2, 3, 4, kNoId}, "1");
  CHECK(ids.type() == ElementType::UInt32);
  CHECK(ids.holds<uint32_t>());
  CHECK(!ids.holds<float>());
  CHECK(ids.size() == 6);
  CHECK(ids.byte_size() == 24);
  CHECK(ids.at<uint32_t>(2, 1) == kNoId);
  CHECK(ids.at<uint32_t>(1, 1) == 4);
  CHECK(ids.value(5) == double(kNoId));
  CHECK_THROWS_AS((void)ids.value(6), Error);
  try {
    (void)ids.floats();
    FAIL("no Error for a float view of uint32 ids");
  } catch (const Error& e) {
    CHECK(e.where() == "channel 'instance'");
    CHECK(e.reason() == "read as float32, but it holds uint32");
  }
  CHECK_THROWS_AS((void)ids.at<float>(0, 0), Error);
  CHECK_THROWS_AS((void)ids.values<uint8_t>(), Error);

  // Each type: zero-filled construction, its size and name.
  const struct {
    ElementType type;
    size_t bytes;
    const char* name;
  } types[] = {{ElementType::UInt8, 1, "uint8"},     {ElementType::UInt16, 2, "uint16"},
               {ElementType::UInt32, 4, "uint32"},   {ElementType::Float32, 4, "float32"},
               {ElementType::Float64, 8, "float64"}};
  for (const auto& t : types) {
    CAPTURE(t.name);
    const Channel c("c", t.type, 4, 3, 2, "m");
    CHECK(c.type() == t.type);
    CHECK(element_size(t.type) == t.bytes);
    CHECK(std::string(element_type_name(t.type)) == t.name);
    CHECK(c.size() == 24);
    CHECK(c.byte_size() == 24 * t.bytes);
    for (size_t i = 0; i < c.size(); ++i) CHECK(c.value(i) == 0.0);
  }
  // A value count that does not match the shape is refused up front.
  CHECK_THROWS_AS(Channel("short", 2, 2, 1, std::vector<float>{1, 2, 3}), Error);
  // Writes through the typed view land in the channel.
  Channel rgba("rgba8", ElementType::UInt8, 2, 1, 4, "1");
  rgba.values<uint8_t>()[7] = 200;
  CHECK(rgba.at<uint8_t>(1, 0, 3) == 200);
  CHECK(rgba == Channel("rgba8", 2, 1, 4, std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 0, 200}, "1"));
  CHECK(!(rgba == Channel("rgba8", 2, 1, 4, std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 0, 200}, "")));  // unit counts
}

TEST_CASE("frame: device floats become host values exactly: integral ids and bytes, -1 the id kNoId") {
  CHECK(device_to_host_value(-1.0f, ElementType::UInt32) == double(kNoId));
  CHECK(device_to_host_value(-1.0f, ElementType::UInt8) == 0.0);  // image data clamps: only ids have "none"
  CHECK(device_to_host_value(16777216.0f, ElementType::UInt32) == 16777216.0);  // 2^24, the largest exact id
  CHECK(device_to_host_value(255.0f, ElementType::UInt8) == 255.0);
  CHECK(device_to_host_value(300.0f, ElementType::UInt8) == 255.0);  // clamped
  CHECK(device_to_host_value(65535.0f, ElementType::UInt16) == 65535.0);
  CHECK(device_to_host_value(7.4f, ElementType::UInt16) == 7.0);  // rounded to nearest
  CHECK(device_to_host_value(0.1f, ElementType::Float64) == double(0.1f));
  CHECK(host_to_device_value(double(kNoId), ElementType::UInt32) == -1.0f);
  CHECK(std::isinf(device_to_host_value(INFINITY, ElementType::Float32)));
  for (ElementType t : {ElementType::UInt8, ElementType::UInt16, ElementType::UInt32}) {
    for (float v : {0.0f, 1.0f, 17.0f, 255.0f})
      CHECK(host_to_device_value(device_to_host_value(v, t), t) == v);
  }
}

TEST_CASE("frame: a typed channel goes to the device as floats and comes back with its type, unit and values") {
  Frame f;
  f.channels.push_back(Channel("instance", 3, 1, 1, std::vector<uint32_t>{5, kNoId, 1u << 20}, "1"));
  f.channels.push_back(Channel("rgba8", 1, 1, 4, std::vector<uint8_t>{0, 17, 254, 255}, "1"));
  f.channels.push_back(Channel("range", 2, 1, 1, std::vector<float>{1.5f, INFINITY}, "m"));
  f.channels.push_back(Channel("lat", 1, 1, 1, std::vector<double>{0.25}, "deg"));  // exact in float
  Device& dev = test::device();
  DeviceFrame d = upload(dev, f);
  CHECK(d.channels[0].type == ElementType::UInt32);
  CHECK(d.channels[0].unit == "1");
  const Frame back = download(dev, d);
  REQUIRE(back.channels.size() == f.channels.size());
  for (size_t i = 0; i < f.channels.size(); ++i) CHECK(back.channels[i] == f.channels[i]);
  // On the device an id is a float and "none" is -1, what the kernels write.
  std::vector<float> device(3);
  dev.queue().enqueueReadBuffer(d.channels[0].buffer, CL_TRUE, 0, 3 * sizeof(float), device.data());
  CHECK(device == std::vector<float>{5.0f, -1.0f, float(1u << 20)});
}

TEST_CASE("frame: pose_at lerps the position and nlerps the rotation over the window, the short way") {
  Frame f;
  f.pose_start.position = {1, 2, 3};
  f.pose_end.position = {3, 2, -1};
  f.pose_start.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  // The same rotation as +0.8 rad, stored in the opposite hemisphere: the
  // rule flips it first and so still turns 0.6 rad, not the long way round.
  Eigen::Quaterniond end(Eigen::AngleAxisd(0.8, Eigen::Vector3d::UnitZ()));
  end.coeffs() *= -1.0;
  f.pose_end.orientation = end;
  for (double s : {0.0, 0.25, 0.5, 1.0}) {
    CAPTURE(s);
    const Pose p = f.pose_at(s);
    CHECK(p.position.isApprox(Eigen::Vector3d(1 + 2 * s, 2, 3 - 4 * s)));
    // Independent reference: both quaternions lie in the (w, z) plane at
    // half-angles 0.1 and 0.4; their nlerp is the chord point at half-angle
    // 0.1 + atan2(s sin 0.3, (1 - s) + s cos 0.3), a z rotation by twice that.
    const double half = std::atan2(s * std::sin(0.3), (1 - s) + s * std::cos(0.3));
    const Eigen::Quaterniond expected(Eigen::AngleAxisd(0.2 + 2 * half, Eigen::Vector3d::UnitZ()));
    CHECK(p.orientation.angularDistance(expected) < 1e-12);
    CHECK(std::abs(p.orientation.norm() - 1) < 1e-12);
  }
  CHECK(f.pose_at(-1).position.isApprox(f.pose_start.position));  // clamped
  CHECK(f.pose_at(2).position.isApprox(f.pose_end.position));
}

namespace {

// A body moving at constant velocity and turning about z: its pose at t is known.
constexpr double kVx = 2.0, kVy = -1.0, kYawRate = 0.5;
Pose body_at(double t) {
  Pose p;
  p.position = {kVx * t, kVy * t, 1.0};
  p.orientation = Eigen::AngleAxisd(kYawRate * t, Eigen::Vector3d::UnitZ());
  return p;
}

void check_pose(const Pose& got, const Pose& mount, double t) {
  const Pose body = body_at(t);
  const Eigen::Vector3d position = body.position + body.orientation * mount.position;
  CHECK((got.position - position).norm() < 1e-9);
  CHECK(got.orientation.angularDistance(body.orientation * mount.orientation) < 1e-9);
}

}  // namespace

TEST_CASE("frame: the manager stamps every frame with its sensor, frame id, window and the sensor's world poses") {
  Scene scene;
  scene.add_instance(scene.add_mesh(make_box({50, 50, 0.1f}), "ground"),
                     Eigen::Affine3f(Eigen::Translation3f(0, 0, -0.1f)));
  World world;
  const BodyId body = world.add_kinematic(body_at(0), ConstantVelocity{{kVx, kVy, 0}, {0, 0, kYawRate}});
  SensorManager manager(scene, world, test::devices(), {.seed = 3});
  Pose mount;
  mount.position = {0.5, -0.2, 0.8};
  mount.orientation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY());
  auto depth = std::make_shared<DepthCamera>("front", Mount{body, mount},
                                             SensorTiming{.rate = 10, .lag = 0.02, .window = 0.04},
                                             DepthCameraParams{16, 9, 1.2, 50});
  depth->set_frame_id("front_optical");
  auto imu = std::make_shared<Imu>("imu", Mount{body, mount}, SensorTiming{.rate = 20, .window = 0.03});
  auto gps = std::make_shared<Gps>("gps", Mount{body, mount}, SensorTiming{.rate = 5, .lag = 0.1, .window = 0.05});
  auto mag = std::make_shared<Magnetometer>("mag", Mount{body, mount}, SensorTiming{.rate = 10});
  for (auto s : std::vector<std::shared_ptr<Sensor>>{depth, imu, gps, mag}) manager.add_sensor(s);
  CHECK(depth->frame_id() == "front_optical");
  CHECK(imu->frame_id() == "imu");  // default: the name
  test::run_and_flush(world, manager, 0.6, 0.01);

  size_t checked = 0;
  for (Sensor* s : std::vector<Sensor*>{depth.get(), imu.get(), gps.get(), mag.get()}) {
    CAPTURE(s->name());
    const auto frames = test::frames_of(*s);
    REQUIRE(frames.size() >= 3);
    for (const Frame& f : frames) {
      CAPTURE(f.sequence);
      CHECK(f.sensor == s->id());
      CHECK(f.sensor_name == s->name());
      CHECK(f.frame_id == s->frame_id());
      CHECK(f.start == doctest::Approx(s->timing().offset + f.sequence / s->timing().rate));
      CHECK(f.end == doctest::Approx(f.start + s->timing().window));
      CHECK(f.available == doctest::Approx(f.end + s->timing().lag));
      check_pose(f.pose_start, mount, f.start);
      check_pose(f.pose_end, mount, f.end);
      ++checked;
    }
  }
  CHECK(checked >= 12);
}

TEST_CASE("frame: every sensor's channels state their element type and unit") {
  Scene scene;
  scene.add_instance(scene.add_mesh(make_box({50, 50, 0.1f}), "ground"),
                     Eigen::Affine3f(Eigen::Translation3f(0, 0, -0.1f)));
  World world;
  const BodyId body = world.add_kinematic(body_at(0), ConstantVelocity{});
  SensorManager manager(scene, world, test::devices(), {.seed = 3});
  Pose down;
  down.orientation = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY());
  auto depth = std::make_shared<DepthCamera>("d", Mount{body, down}, SensorTiming{.rate = 10}, DepthCameraParams{8, 4, 1.2, 50});
  auto imu = std::make_shared<Imu>("imu", Mount{body, Pose{}}, SensorTiming{.rate = 10});
  auto mag = std::make_shared<Magnetometer>("mag", Mount{body, Pose{}}, SensorTiming{.rate = 10});
  for (auto s : std::vector<std::shared_ptr<Sensor>>{depth, imu, mag}) manager.add_sensor(s);
  test::run_and_flush(world, manager, 0.1, 0.01);
  const auto expect = [](const Frame& f, const char* name, ElementType type, const char* unit) {
    CAPTURE(name);
    const Channel& c = f.channel(name);
    CHECK(c.type() == type);
    CHECK(c.unit == unit);
  };
  const Frame d = *depth->output().pop(), i = *imu->output().pop(), m = *mag->output().pop();
  expect(d, "range", ElementType::Float32, "m");
  expect(i, "accel", ElementType::Float32, "m/s^2");
  expect(i, "gyro", ElementType::Float32, "rad/s");
  expect(i, "accel_true", ElementType::Float32, "m/s^2");
  expect(m, "field", ElementType::Float32, "T");
  CHECK_THROWS_AS((void)d.channel("no such channel"), Error);
}
