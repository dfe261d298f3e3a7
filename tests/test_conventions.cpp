// docs/conventions.md, statement by statement: each test case is named
// "conventions: <section>: ..." after the section it checks, against scenes
// whose answer follows from the document alone (a box at a known place, a
// wall at a known distance), never from the implementation's own tables.
#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <set>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/lidar_types.h"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "tests/lidar_support.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
using sensorcl::test::scan;

namespace {

// An axis-aligned box of half extents `half` centred at `centre`, a perfect
// lidar reflector.
InstanceId add_box(Scene& scene, Eigen::Vector3f centre, Eigen::Vector3f half, uint32_t class_id = 0) {
  Mesh box = make_box(half);
  box.materials[0].lidar_reflectance = 1.0f;
  return scene.add_instance(scene.add_mesh(std::move(box), "box"), Eigen::Affine3f(Eigen::Translation3f(centre)), 0,
                            class_id);
}

// Ideal beams (no divergence, no noise) over `hfov`, one ring per elevation.
LidarParams ideal(uint32_t columns, double hfov, std::vector<double> elevations, ScanDirection direction) {
  LidarParams p;
  p.columns = columns;
  p.channels = static_cast<uint32_t>(elevations.size());
  p.elevations = std::move(elevations);
  p.hfov = hfov;
  p.scan_direction = direction;
  p.h_divergence = p.v_divergence = 0;
  p.min_range = 0.1;
  p.max_range = 200;
  return p;
}

// One frame of `p` from a lidar at the world origin (or on `pose`).
Frame one_frame(const Scene& scene, const LidarParams& p, SensorTiming timing = {.rate = 10}, Pose body = {},
                Pose mount = {}) {
  World world;
  const BodyId b = world.add_kinematic(body, ConstantVelocity{});
  return scan(scene, world, std::make_shared<Lidar>("l", Mount{b, mount}, timing, p), 1).at(0);
}

// The azimuth the document gives column i.
double documented_azimuth(const LidarParams& p, uint32_t i) {
  const double s = p.scan_direction == ScanDirection::Clockwise ? -1.0 : 1.0;
  return s * (-p.hfov / 2 + p.hfov * (i + 0.5) / p.columns);
}

// Columns of ring 0 with a return.
std::vector<uint32_t> columns_with_returns(const Frame& f) {
  const Channel& range = *f.find("range");
  std::vector<uint32_t> out;
  for (uint32_t i = 0; i < range.width; ++i)
    if (!std::isnan(range.at(i, 0))) out.push_back(i);
  return out;
}

double norm(const LidarPoint& q) { return std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z); }

const char* name(ScanDirection d) { return d == ScanDirection::Clockwise ? "clockwise" : "anticlockwise"; }

}  // namespace

TEST_CASE("conventions: Axes and units: forward is +x, left is +y, up is +z; positive elevation looks up; metres") {
  Scene scene;
  const InstanceId front = add_box(scene, {10.5f, 0, 0}, {0.5f, 0.5f, 0.5f});   // face at x = 10
  const InstanceId left = add_box(scene, {0, 6.5f, 0}, {0.5f, 0.5f, 0.5f});     // face at y = 6
  const InstanceId ceiling = add_box(scene, {0, 0, 4.5f}, {100, 100, 0.5f});    // face at z = 4
  const Frame f = one_frame(scene, ideal(720, 2 * M_PI, {0.0, 0.5}, ScanDirection::Clockwise));
  std::map<uint32_t, int> seen;
  for (const LidarPoint& q : lidar_points(f)) {
    ++seen[q.instance];
    const double az = std::atan2(q.y, q.x);
    if (q.instance == front) {
      CHECK(q.x == doctest::Approx(10).epsilon(1e-5));
      CHECK(std::abs(az) < 0.051);  // atan(0.5 / 10)
    } else if (q.instance == left) {
      CHECK(q.y == doctest::Approx(6).epsilon(1e-5));
      CHECK(std::abs(az - M_PI / 2) < 0.084);  // atan(0.5 / 6)
    } else {
      REQUIRE(q.instance == ceiling);
      CHECK(q.ring == 1);  // elevation +0.5 looks up, at the ceiling
      CHECK(q.z == doctest::Approx(4).epsilon(1e-5));
      CHECK(norm(q) == doctest::Approx(4 / std::sin(0.5)).epsilon(1e-5));  // a range in metres
    }
  }
  CHECK(seen[front] > 0);
  CHECK(seen[left] > 0);
  CHECK(seen[ceiling] == 720);
  CHECK(World().gravity() == Eigen::Vector3d(0, 0, -9.81));  // down is -z
  CHECK(ExternalWorld().gravity() == Eigen::Vector3d(0, 0, -9.81));
}

TEST_CASE("conventions: Axes and units: intensity 1 is the whole beam back from a perpendicular perfect reflector") {
  Scene scene;
  add_box(scene, {12.5f, 0, 0}, {0.5f, 5, 5});
  const Frame f = one_frame(scene, ideal(1, 0.01, {0.0}, ScanDirection::Clockwise));
  CHECK(f.find("range")->at(0, 0) == doctest::Approx(12).epsilon(1e-6));
  CHECK(f.find("intensity")->at(0, 0) == doctest::Approx(1).epsilon(1e-5));
}

TEST_CASE("conventions: Poses: sensor-to-world = body pose o mount pose; quaternions are constructed (w, x, y, z)") {
  // Body at (5, 0, 0) yawed +90 deg (its x along world +y); the mount 1 m
  // ahead of the body and yawed +90 deg more: the sensor sits at world
  // (5, 1, 0) looking along world -x, at a wall whose face is x = -4.5.
  Scene scene;
  add_box(scene, {-5, 1, 0}, {0.5f, 3, 3});
  Pose body, mount;
  body.position = {5, 0, 0};
  body.orientation = Eigen::Quaterniond(std::cos(M_PI / 4), 0, 0, std::sin(M_PI / 4));
  mount.position = {1, 0, 0};
  mount.orientation = Eigen::Quaterniond(std::cos(M_PI / 4), 0, 0, std::sin(M_PI / 4));
  const Frame f = one_frame(scene, ideal(21, 0.4, {-0.1, 0.0, 0.1}, ScanDirection::Clockwise), {.rate = 10}, body, mount);
  const Pose sensor = compose(body, mount);
  CHECK((sensor.position - Eigen::Vector3d(5, 1, 0)).norm() < 1e-12);
  CHECK(body.orientation.coeffs()[3] == doctest::Approx(std::cos(M_PI / 4)));  // stored x, y, z, w
  CHECK(body.orientation.coeffs()[2] == doctest::Approx(std::sin(M_PI / 4)));
  const auto points = lidar_points(f);
  CHECK(points.size() == 21 * 3);
  for (const LidarPoint& q : points) {
    CHECK(q.x > 9.49f);  // straight ahead of the sensor: 9.5 m away
    const Eigen::Vector3d world = sensor.orientation * Eigen::Vector3d(q.x, q.y, q.z) + sensor.position;
    CHECK(world.x() == doctest::Approx(-4.5).epsilon(1e-5));
    CHECK(std::abs(world.y() - 1) < 2.1);  // 9.5 tan(0.2) either side
  }
}

TEST_CASE("conventions: Timing: start = offset + k / rate, end = start + window, available = end + lag, never seen earlier") {
  Scene scene;
  add_box(scene, {10.5f, 0, 0}, {0.5f, 5, 5});
  World world;
  const BodyId b = world.add_kinematic(Pose{}, ConstantVelocity{});
  const SensorTiming timing{.rate = 10, .lag = 0.03, .window = 0.05, .offset = 0.02};
  auto lidar = std::make_shared<Lidar>("l", Mount{b, Pose{}}, timing, ideal(8, 0.2, {0.0}, ScanDirection::Clockwise));
  SensorManager manager(scene, world, test::devices());
  manager.add_sensor(lidar);
  uint64_t next = 0;
  for (int step = 0; step < 60; ++step) {
    world.step(0.01);
    manager.update();
    while (auto f = lidar->output().pop()) {
      CAPTURE(f->sequence);
      CHECK(f->sequence == next++);
      const double k = double(f->sequence);
      CHECK(f->start == doctest::Approx(0.02 + k / 10));
      CHECK(f->end == doctest::Approx(f->start + 0.05));
      CHECK(f->available == doctest::Approx(f->end + 0.03));
      CHECK(world.time() >= f->available - 1e-9);  // never before it is available
      CHECK(world.time() < f->available + 0.02);  // and delivered by the update that finds it due
    }
  }
  CHECK(next >= 5);  // frames 0..4 are due by t = 0.6 s
}

TEST_CASE("conventions: Azimuth and scan direction: column i at s (-hfov/2 + hfov (i + 1/2) / columns)") {
  // Thin posts (0.06 m wide at 10 m: a third of a column) at the centres of
  // chosen columns; each must be seen by exactly the column the document names.
  const uint32_t columns = 360;  // 1 degree per column
  const double deg = M_PI / 180;
  for (ScanDirection dir : {ScanDirection::Clockwise, ScanDirection::Anticlockwise}) {
    CAPTURE(name(dir));
    const LidarParams p = ideal(columns, 2 * M_PI, {0.0}, dir);
    struct Case {
      double azimuth;
      uint32_t clockwise_column, anticlockwise_column;
    };
    // back-left of straight back, left, front-right, back-right
    const Case cases[] = {{179.5 * deg, 0, 359}, {89.5 * deg, 90, 269}, {-10.5 * deg, 190, 169}, {-179.5 * deg, 359, 0}};
    for (const Case& c : cases) {
      CAPTURE(c.azimuth);
      Scene scene;
      add_box(scene, {float(10 * std::cos(c.azimuth)), float(10 * std::sin(c.azimuth)), 0}, {0.03f, 0.03f, 1});
      const uint32_t expected = dir == ScanDirection::Clockwise ? c.clockwise_column : c.anticlockwise_column;
      CHECK(documented_azimuth(p, expected) == doctest::Approx(c.azimuth).epsilon(1e-12));
      const auto hit = columns_with_returns(one_frame(scene, p));
      REQUIRE(hit.size() == 1);
      CHECK(hit[0] == expected);
    }
  }
}

TEST_CASE("conventions: Azimuth and scan direction: the field is centred on +x; clockwise azimuth falls with the column") {
  Scene scene;
  add_box(scene, {20.5f, 0, 0}, {0.5f, 50, 50});
  for (ScanDirection dir : {ScanDirection::Clockwise, ScanDirection::Anticlockwise}) {
    CAPTURE(name(dir));
    const LidarParams p = ideal(11, 1.0, {0.0}, dir);
    const auto points = lidar_points(one_frame(scene, p));
    REQUIRE(points.size() == 11);
    for (uint32_t i = 0; i < 11; ++i) {
      const double az = std::atan2(points[i].y, points[i].x);
      CHECK(az == doctest::Approx(documented_azimuth(p, i)).epsilon(1e-5).scale(1));
      if (i > 0) {
        const double previous = std::atan2(points[i - 1].y, points[i - 1].x);
        CHECK((dir == ScanDirection::Clockwise ? az < previous : az > previous));
      }
    }
    CHECK(std::abs(points[5].y) < 1e-4f);  // the middle column looks straight ahead
  }
}

TEST_CASE("conventions: Azimuth and scan direction: LidarParams and the presets default to clockwise") {
  CHECK(LidarParams{}.scan_direction == ScanDirection::Clockwise);
  CHECK(hdl32e().scan_direction == ScanDirection::Clockwise);
  CHECK(vlp16().scan_direction == ScanDirection::Clockwise);
}

TEST_CASE("conventions: Rings: uniform elevations include both end values, ring 0 the lowest; tables keep their order") {
  Scene scene;
  add_box(scene, {10.5f, 0, 0}, {0.5f, 50, 50});  // face x = 10
  LidarParams p = ideal(1, 0.01, {}, ScanDirection::Clockwise);
  p.elevations.clear();
  p.channels = 5;
  p.vfov_min = -0.2;
  p.vfov_max = 0.2;
  auto z_of_rings = [&](const LidarParams& params) {
    std::vector<double> z(params.channels, NAN);
    for (const LidarPoint& q : lidar_points(one_frame(scene, params))) z.at(q.ring) = q.z;
    return z;
  };
  const auto z = z_of_rings(p);
  for (uint32_t j = 0; j < 5; ++j) CHECK(z[j] == doctest::Approx(10 * std::tan(-0.2 + 0.1 * j)).epsilon(1e-5));
  p.channels = 1;
  p.vfov_max = 0.4;  // one channel: the middle, 0.1
  CHECK(z_of_rings(p)[0] == doctest::Approx(10 * std::tan(0.1)).epsilon(1e-5));
  const auto table = z_of_rings(ideal(1, 0.01, {0.1, -0.15, 0.05}, ScanDirection::Clockwise));
  CHECK(table[0] == doctest::Approx(10 * std::tan(0.1)).epsilon(1e-5));
  CHECK(table[1] == doctest::Approx(10 * std::tan(-0.15)).epsilon(1e-5));
  CHECK(table[2] == doctest::Approx(10 * std::tan(0.05)).epsilon(1e-5));
  for (const LidarParams& preset : {hdl32e(), vlp16()})
    for (size_t j = 1; j < preset.elevations.size(); ++j) CHECK(preset.elevations[j] > preset.elevations[j - 1]);
}

TEST_CASE("conventions: Point order: ring-major, then column, then return, in every channel") {
  Scene scene;
  add_box(scene, {10.5f, 0, 0}, {0.5f, 3, 3});  // the outer columns miss
  LidarParams p = ideal(9, 1.6, {-0.2, 0.0, 0.2}, ScanDirection::Clockwise);
  p.return_mode = ReturnMode::Dual;  // R = 2; one wall: return 1 never valid
  const SensorTiming timing{.rate = 10, .window = 0.09};
  const Frame f = one_frame(scene, p, timing);
  const Channel& pts = *f.find("points");
  const Channel& range = *f.find("range");
  const Channel& intensity = *f.find("intensity");
  REQUIRE(pts.width == 9 * 3 * 2);
  for (const char* image : {"range", "intensity", "instance", "class"}) {
    CAPTURE(image);
    const Channel& c = *f.find(image);
    CHECK(c.width == 9);  // columns
    CHECK(c.height == 3);  // rings
    CHECK(c.components == 2);  // returns
  }
  std::set<uint32_t> rings_with_returns;
  for (uint32_t j = 0; j < 3; ++j)
    for (uint32_t i = 0; i < 9; ++i)
      for (uint32_t k = 0; k < 2; ++k) {
        CAPTURE(j);
        CAPTURE(i);
        CAPTURE(k);
        const size_t o = (size_t(j) * 9 + i) * 2 + k;
        const float* v = &pts.floats()[o * SCL_LIDAR_POINT_FLOATS];
        CHECK(v[4] == float(j));                                  // ring
        CHECK(v[5] == doctest::Approx(0.09 * i / 9).epsilon(1e-6));  // the column's time
        CHECK(v[6] == float(k));                                  // return
        if (v[7] == 1.0f) {
          rings_with_returns.insert(j);
          CHECK(k == 0);
          const double r = std::sqrt(double(v[0]) * v[0] + double(v[1]) * v[1] + double(v[2]) * v[2]);
          CHECK(r == doctest::Approx(range.at(i, j, k)).epsilon(1e-6));
          CHECK(v[3] == intensity.at(i, j, k));
          CHECK(std::atan2(v[1], v[0]) == doctest::Approx(documented_azimuth(p, i)).epsilon(1e-5));
        } else {
          CHECK(std::isnan(v[0]));
          CHECK(std::isnan(range.at(i, j, k)));
        }
      }
  CHECK(rings_with_returns.size() == 3);
  // lidar_points keeps that order.
  const auto points = lidar_points(f);
  REQUIRE(points.size() > 3);
  for (size_t n = 1; n < points.size(); ++n) {
    const auto key = [](const LidarPoint& q) { return std::make_pair(q.ring, q.time); };
    CHECK(key(points[n - 1]) < key(points[n]));
  }
}

TEST_CASE("conventions: Time offsets: column i fires window i / columns after the start, 0 without a window") {
  Scene scene;
  add_box(scene, {20.5f, 0, 0}, {0.5f, 50, 50});
  for (double window : {0.0, 0.1}) {
    CAPTURE(window);
    const LidarParams p = ideal(50, 1.0, {-0.1, 0.1}, ScanDirection::Clockwise);
    const auto points = lidar_points(one_frame(scene, p, {.rate = 10, .window = window}));
    REQUIRE(points.size() == 100);
    for (size_t n = 0; n < points.size(); ++n) {
      const uint32_t i = n % 50;  // ring-major: column n % columns
      CHECK(points[n].time == doctest::Approx(window * i / 50).epsilon(1e-6));
      // Clockwise: later points look further right.
      if (window > 0 && i > 0) {
        CHECK(points[n].time > points[n - 1].time);
        CHECK(std::atan2(points[n].y, points[n].x) < std::atan2(points[n - 1].y, points[n - 1].x));
      }
    }
  }
}

TEST_CASE("conventions: Time offsets: a point is in the sensor frame of its column's moment, the pose interpolated") {
  // The sensor yaws at `spin` over the window in front of the plane x = d:
  // column i sees it from the yaw of its moment, so its range is
  // d / cos(yaw_i + a_i), and its point, in the sensor frame of then, lies
  // along a_i.
  const double d = 15, w = 0.08, spin = 4.0;
  Scene scene;
  add_box(scene, {float(d) + 0.5f, 0, 0}, {0.5f, 100, 100});
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{0, 0, 0}, {0, 0, spin}});
  const LidarParams p = ideal(40, 0.3, {0.0}, ScanDirection::Clockwise);
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10, .window = w}, p);
  const auto points = lidar_points(scan(scene, world, lidar, 1).at(0));
  REQUIRE(points.size() == 40);
  const double half = 0.5 * spin * w;
  for (uint32_t i = 0; i < 40; ++i) {
    CAPTURE(i);
    const double f = i / 40.0, a = documented_azimuth(p, i);
    const double yaw = 2 * std::atan2(f * std::sin(half), 1 - f + f * std::cos(half));
    const double range = d / std::cos(yaw + a);
    CHECK(norm(points[i]) == doctest::Approx(range).epsilon(1e-5));
    CHECK(std::atan2(points[i].y, points[i].x) == doctest::Approx(a).epsilon(1e-5).scale(1));
  }
}

TEST_CASE("conventions: Semantic ids: an echo of several sample rays takes the ids of its strongest sample") {
  // One beam of 3 x 3 samples on the plane x = 20, one echo: its left sample
  // column (y = +0.013 m) on box A, the other two on box B. The strongest
  // sample decides, not the majority.
  for (bool a_bright : {true, false}) {
    CAPTURE(a_bright);
    Scene scene;
    Mesh a = make_box({0.5f, 5, 5}), b = make_box({0.5f, 5, 5});
    a.materials[0].lidar_reflectance = a_bright ? 1.0f : 0.2f;
    b.materials[0].lidar_reflectance = a_bright ? 0.2f : 1.0f;
    const InstanceId box_a = scene.add_instance(scene.add_mesh(std::move(a), "a"),
                                                Eigen::Affine3f(Eigen::Translation3f(20.5f, 5.01f, 0)), 0, 1);
    const InstanceId box_b = scene.add_instance(scene.add_mesh(std::move(b), "b"),
                                                Eigen::Affine3f(Eigen::Translation3f(20.5f, -4.99f, 0)), 0, 2);
    LidarParams p = ideal(1, 0.01, {0.0}, ScanDirection::Clockwise);
    p.sample_radius = 2;
    p.h_divergence = p.v_divergence = 2e-3;  // samples at 0, +-0.67 mrad (+-0.013 m at 20 m)
    const auto points = lidar_points(one_frame(scene, p));
    REQUIRE(points.size() == 1);
    CHECK(points[0].instance == (a_bright ? box_a : box_b));
    CHECK(points[0].class_id == (a_bright ? 1u : 2u));
    // One echo of all nine samples: 3 on A, 6 on B.
    CHECK(points[0].intensity == doctest::Approx(a_bright ? (3 * 1.0 + 6 * 0.2) / 9 : (3 * 0.2 + 6 * 1.0) / 9).epsilon(1e-4));
  }
}

TEST_CASE("conventions: Semantic ids: a return carries the Scene instance index and class_id of its surface") {
  Scene scene;
  add_box(scene, {0, 0, -50}, {1, 1, 1}, 9);  // out of sight: instance 0 is never seen
  const InstanceId car = add_box(scene, {8, 3, 0}, {1, 1, 1}, 4);
  const InstanceId wall = add_box(scene, {-12.5f, 0, 0}, {0.5f, 6, 6}, 11);
  LidarParams p = ideal(360, 2 * M_PI, {-0.05, 0.0, 0.05}, ScanDirection::Clockwise);
  p.sample_radius = 2;  // 9 sample rays per beam: ids of the strongest sample
  p.h_divergence = p.v_divergence = 2e-3;
  const Frame f = one_frame(scene, p);
  std::map<uint32_t, int> per_instance;
  for (const LidarPoint& q : lidar_points(f)) {
    ++per_instance[q.instance];
    if (q.instance == car) {
      CHECK(q.class_id == 4);
      // On its faces: an echo's range is the mean of its samples', which
      // round a corner by up to the spot's size (2 mrad at 9 m).
      CHECK(std::abs(std::max(std::abs(q.x - 8), std::abs(q.y - 3)) - 1) < 0.02);
    } else {
      REQUIRE(q.instance == wall);
      CHECK(q.class_id == 11);
      CHECK(q.x == doctest::Approx(-12).epsilon(1e-4));
    }
  }
  CHECK(per_instance[car] > 0);
  CHECK(per_instance[wall] > 0);
  CHECK(per_instance.size() == 2);
  // The id channels: uint32, kNoLidarId exactly where there is no return.
  const Channel& range = *f.find("range");
  const Channel& instance = *f.find("instance");
  const Channel& class_id = *f.find("class");
  REQUIRE(instance.size() == range.size());
  REQUIRE(class_id.size() == range.size());
  for (size_t o = 0; o < range.size(); ++o) {
    CHECK((instance.values<uint32_t>()[o] == kNoLidarId) == std::isnan(range.floats()[o]));
    CHECK((class_id.values<uint32_t>()[o] == kNoLidarId) == std::isnan(range.floats()[o]));
  }
}

TEST_CASE("conventions: Semantic ids: of dual returns each comes from its own surface; frames without ids give kNoLidarId") {
  // The beam's 81 samples straddle a near wall's edge: the near wall (5 of 9
  // sample columns) is strongest, the far wall last.
  Scene scene;
  const InstanceId near = add_box(scene, {50.5f, 50 - 0.01f, 0}, {0.5f, 50, 50}, 1);
  const InstanceId far = add_box(scene, {60.5f, 0, 0}, {0.5f, 100, 100}, 2);
  LidarParams p = ideal(1, 0.01, {0.0}, ScanDirection::Clockwise);
  p.sample_radius = 5;
  p.h_divergence = p.v_divergence = 3e-3;
  p.return_mode = ReturnMode::Dual;
  const auto points = lidar_points(one_frame(scene, p));
  REQUIRE(points.size() == 2);
  CHECK(points[0].instance == near);
  CHECK(points[0].class_id == 1);
  CHECK(points[0].x == doctest::Approx(50).epsilon(1e-5));
  CHECK(points[1].instance == far);
  CHECK(points[1].class_id == 2);
  CHECK(points[1].x == doctest::Approx(60).epsilon(1e-5));

  Frame bare;  // "points" only, as a user's own lidar frame may be
  bare.channels.push_back(Channel("points", 1, 1, SCL_LIDAR_POINT_FLOATS, std::vector<float>{1, 2, 3, 0.5f, 0, 0, 0, 1}));
  const auto bare_points = lidar_points(bare);
  REQUIRE(bare_points.size() == 1);
  CHECK(bare_points[0].instance == kNoLidarId);
  CHECK(bare_points[0].class_id == kNoLidarId);
  bare.channels.push_back(Channel("instance", 2, 1, 1, std::vector<uint32_t>{0, 0}));  // a size not the points'
  CHECK_THROWS_AS(lidar_points(bare), Error);
  bare.channels.back() = Channel("instance", 1, 1, 1, std::vector<float>{0});  // not uint32
  CHECK_THROWS_AS(lidar_points(bare), Error);
}
