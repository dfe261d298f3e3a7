// Rendering on devices of another process (engine/remote_render.hpp), with
// the transport replaced by a loopback: every task crosses as bytes (its
// snapshots, the request, the output) to a RenderServer that holds its own
// copy of the scene and rig, as another rank would. The frames must be the
// bytes of a run on local devices only.
#include <doctest/doctest.h>

#include <cstring>
#include <string_view>

#include <set>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/remote_render.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

// A world as each process builds it: a depth camera and a rolling lidar with
// range noise (the request's stream must reach the far side), and a wall
// that moves and turns (a snapshot per frame, a motion top level per scan).
struct Side {
  Scene scene;
  World world;
  std::vector<std::shared_ptr<RayTracedSensor>> cameras;
  std::shared_ptr<AccessPoint> raw;  // a tap of the lidar
  BodyId wall = 0;

  Side() {
    const MeshId box = scene.add_mesh(make_box({0.5f, 20.0f, 20.0f}), "wall");
    scene.add_instance(box, Eigen::Affine3f(Eigen::Translation3f(20.5f, 0, 0)));
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
    wall = world.add_kinematic(Pose{}, ConstantVelocity{{4.0, 0, 0}, {0, 0, 0.3}});
    DepthCameraParams c;
    c.width = 24, c.height = 16, c.hfov = 0.6;
    cameras.push_back(std::make_shared<DepthCamera>("camera", Mount{body, Pose{}}, SensorTiming{.rate = 10}, c));
    LidarParams l;
    l.columns = 90, l.channels = 2, l.elevations = {0.0, 0.05}, l.hfov = 1.0;
    l.noise.range = 0.05;
    // Fewer rays than the camera: the plan puts it on the second device, the remote one.
    cameras.push_back(std::make_shared<Lidar>("lidar", Mount{body, Pose{}}, SensorTiming{.rate = 10, .window = 0.1}, l));
    raw = cameras[1]->add_access_point("raw");
  }
  void add_to(SensorManager& m) {
    for (auto& c : cameras) m.add_sensor(c);
    Pose offset;
    offset.position = {20.5, 0, 0};
    m.attach_instance(0, wall, offset);
  }
};

// The loopback: one remote device, served at once on this thread.
class Loopback : public RemoteDevices, public RenderQueue {
public:
  explicit Loopback(Side& far) : ids_(far.scene, far.world, test::devices()) {
    std::vector<std::shared_ptr<Sensor>> rig;
    for (auto& c : far.cameras) {
      ids_.add_sensor(c);
      rig.push_back(c);
    }
    server_ = std::make_unique<RenderServer>(far.scene, rig, test::devices());
  }
  std::vector<std::string> labels() const override { return {"loopback"}; }
  std::unique_ptr<RenderQueue> open(size_t) override {
    struct Forward : RenderQueue {
      Loopback& to;
      explicit Forward(Loopback& l) : to(l) {}
      std::future<FrameOutput> submit(RenderTask t) override { return to.submit(std::move(t)); }
      uint64_t top_level_uploads() const override { return to.snapshots_.size(); }
      uint64_t frames_rendered() const override { return to.frames_; }
    };
    return std::make_unique<Forward>(*this);
  }
  std::future<FrameOutput> submit(RenderTask task) override {
    for (const auto* s : {&task.scene_start, &task.scene_end, &task.scene_motion})
      if (*s && snapshots_.insert((*s)->key).second) server_->add_snapshot(encode_snapshot(**s));
    const RenderRequest request = decode_request(encode_request(task));
    FrameOutput far = server_->submit(0, request).get();
    const auto bytes = encode_output(far, server_->sensor(request.sensor));
    task.result.set_value(decode_output(bytes, *task.sensor));
    ++frames_;
    return task.result.get_future();
  }
  uint64_t top_level_uploads() const override { return 0; }
  uint64_t frames_rendered() const override { return frames_; }

  std::set<uint64_t> snapshots_;  // keys sent
  uint64_t frames_ = 0;

private:
  SensorManager ids_;  // numbers the far rig as the near manager does
  std::unique_ptr<RenderServer> server_;
};

void run(Side& side, SensorManager& m) {
  m.update();
  for (int i = 0; i < 60; ++i) {
    side.world.step(0.01);
    m.update();
  }
  m.flush();
}

std::vector<Frame> drain(AccessPoint& point) {
  std::vector<Frame> frames;
  while (auto f = point.pop()) frames.push_back(*f);
  return frames;
}

void check_same(const std::vector<Frame>& a, const std::vector<Frame>& b) {
  REQUIRE(a.size() == b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].sensor_name == b[i].sensor_name);
    CHECK(a[i].sequence == b[i].sequence);
    CHECK(a[i].start == b[i].start);
    CHECK(a[i].available == b[i].available);
    CHECK(a[i].pose_end.position == b[i].pose_end.position);
    REQUIRE(a[i].channels.size() == b[i].channels.size());
    for (size_t c = 0; c < a[i].channels.size(); ++c) CHECK(a[i].channels[c] == b[i].channels[c]);
  }
}

}  // namespace

TEST_CASE("remote render: frames rendered across the wire are the bytes of a local render, taps included") {
  Side local;
  SensorManager reference(local.scene, local.world, test::devices(), {.seed = 9});
  local.add_to(reference);
  run(local, reference);

  Side near, far;
  auto loopback = std::make_shared<Loopback>(far);
  ManagerOptions options{.seed = 9};
  options.remote_devices = loopback;
  SensorManager split(near.scene, near.world, test::devices(), options);
  near.add_to(split);
  run(near, split);

  // The camera on the local device, the lidar across the wire.
  REQUIRE(split.plan().device_count == test::devices().size() + 1);
  REQUIRE(split.plan().device_of(1) == test::devices().size());
  CHECK(loopback->frames_ == 6);  // scans end at 0.1 ... 0.6 s
  // The wall moves: each scan names its motion top level and its start and
  // end moments (shared with the scans beside it).
  CHECK(loopback->snapshots_.size() >= 2 * 6 + 1);
  CHECK(split.report().back().device == "loopback");
  for (size_t c = 0; c < 2; ++c) check_same(drain(local.cameras[c]->output()), drain(near.cameras[c]->output()));
  check_same(drain(*local.raw), drain(*near.raw));
}

TEST_CASE("remote render: a malformed message throws sensorcl::Error, never reads past its end") {
  Side side;
  SensorManager ids(side.scene, side.world, test::devices());
  side.add_to(ids);
  FrameOutput out;
  out.frame.sensor_name = "lidar";
  out.frame.channels.emplace_back("range", ElementType::Float32, 3, 2, 1, "m");
  out.frame.channels.emplace_back("ids", ElementType::UInt32, 3, 2, 1, "1");
  out.taps.emplace_back(side.raw, out.frame);
  const auto bytes = encode_output(out, *side.cameras[1]);
  const FrameOutput back = decode_output(bytes, *side.cameras[1]);
  CHECK(back.frame.channels == out.frame.channels);
  REQUIRE(back.taps.size() == 1);
  CHECK(back.taps[0].first == side.raw);
  for (size_t n = 0; n < bytes.size(); n += 7)
    CHECK_THROWS_AS(decode_output(std::span(bytes).first(n), *side.cameras[1]), Error);
  auto longer = bytes;
  longer.push_back(0);
  CHECK_THROWS_AS(decode_output(longer, *side.cameras[1]), Error);
  // A tap index that is not a tap of the receiving sensor.
  CHECK_THROWS_AS(decode_output(bytes, *side.cameras[0]), Error);
  // A shape whose byte count wraps to the message's (2^31 x 2^31 floats:
  // 2^64 bytes, 0 mod 2^64) is refused, not allocated (fuzz_remote's find).
  FrameOutput empty;
  empty.frame.channels.emplace_back("void", ElementType::Float32, 0, 1, 1, "m");
  auto wrapped = encode_output(empty, *side.cameras[1]);
  const std::string_view text(reinterpret_cast<const char*>(wrapped.data()), wrapped.size());
  const size_t name_at = text.find("void");
  REQUIRE(name_at != std::string_view::npos);
  const size_t width_at = name_at + 4 + sizeof(uint64_t) + 1;  // after the name and the unit "m"
  const uint32_t shape[2] = {1u << 31, 1u << 31};
  std::memcpy(wrapped.data() + width_at, shape, sizeof shape);
  CHECK_THROWS_WITH_AS(decode_output(wrapped, *side.cameras[1]), doctest::Contains("bytes for its shape"), Error);

  SceneSnapshot snap;
  snap.key = 3;
  snap.top = side.scene.build_top_level(side.scene.transforms());
  const auto packet = encode_snapshot(snap);
  CHECK(decode_snapshot(packet)->top.instances.size() == 1);
  for (size_t n = 0; n < packet.size(); n += 5) CHECK_THROWS_AS(decode_snapshot(std::span(packet).first(n)), Error);
}
