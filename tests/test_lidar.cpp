// The lidar against analytic answers: planes, a box room, noise statistics,
// the report's two-wall experiment (Figure 4.5), return modes, rolling scan.
#include <algorithm>
#include <doctest/doctest.h>

#include <cmath>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/lidar_types.h"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/lidar.hpp"
#include "tests/smooth_triangle.hpp"
#include "tests/lidar_support.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
using sensorcl::test::scan;

namespace {

Mesh slab(Eigen::Vector3f half, float reflectance) {
  Mesh m = make_box(half);
  m.materials[0].lidar_reflectance = reflectance;
  return m;
}

LidarParams narrow(uint32_t columns, uint32_t channels, double hfov, double vmin, double vmax) {
  LidarParams p;
  p.columns = columns;
  p.channels = channels;
  p.hfov = hfov;
  p.vfov_min = vmin;
  p.vfov_max = vmax;
  p.h_divergence = p.v_divergence = 0;
  p.min_range = 0.1;
  p.max_range = 200;
  return p;
}

// A wall whose face is the plane x = d, facing the origin.
Scene wall_at(float d, float reflectance = 1.0f) {
  Scene s;
  s.add_instance(s.add_mesh(slab({0.5f, 100, 100}, reflectance), "wall"),
                 Eigen::Affine3f(Eigen::Translation3f(d + 0.5f, 0, 0)));
  return s;
}

// Column c's azimuth as docs/conventions.md states it.
double azimuth(const LidarParams& p, uint32_t c) {
  const double sign = p.scan_direction == ScanDirection::Clockwise ? -1.0 : 1.0;
  return sign * (-0.5 * p.hfov + p.hfov * (c + 0.5) / p.columns);
}

}  // namespace

TEST_CASE("lidar: facing a plane at distance d every beam returns d along its direction") {
  const float d = 23.5f;
  Scene scene = wall_at(d, 0.8f);
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  const LidarParams p = narrow(64, 8, 1.0, -0.3, 0.3);
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  const auto frames = scan(scene, world, lidar, 1);
  REQUIRE(frames.size() == 1);
  const Channel& range = *frames[0].find("range");
  const Channel& intensity = *frames[0].find("intensity");
  const auto elev = lidar->channel_elevations();
  for (uint32_t ch = 0; ch < p.channels; ++ch)
    for (uint32_t c = 0; c < p.columns; ++c) {
      const double cosine = std::cos(elev[ch]) * std::cos(azimuth(p, c));
      CHECK(range.at(c, ch) == doctest::Approx(d / cosine).epsilon(2e-6));
      CHECK(intensity.at(c, ch) == doctest::Approx(0.8 * cosine).epsilon(1e-4));  // reflectance x cos(incidence)
    }
  const auto points = lidar_points(frames[0]);
  CHECK(points.size() == p.columns * p.channels);
  for (const auto& pt : points) CHECK(pt.x == doctest::Approx(d).epsilon(2e-6));
}

TEST_CASE("lidar: points of a scan inside a box room lie on its faces") {
  Scene scene;
  scene.add_instance(scene.add_mesh(slab({5, 4, 3}, 0.5f), "room"), Eigen::Affine3f(Eigen::Translation3f(0.5f, -0.3f, 0.2f)));
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  LidarParams p = vlp16();
  p.columns = 360;
  p.noise = {};
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  const auto points = lidar_points(scan(scene, world, lidar, 1).at(0));
  CHECK(points.size() == 360 * 16);  // closed room: every beam returns
  for (const auto& pt : points) {
    const double dx = std::abs(std::abs(pt.x - 0.5) - 5), dy = std::abs(std::abs(pt.y + 0.3) - 4),
                 dz = std::abs(std::abs(pt.z - 0.2) - 3);
    CHECK(std::min({dx, dy, dz}) < 2e-4);
  }
}

TEST_CASE("lidar: measured noise matches its sigmas, zero noise is exact, every run is repeatable") {
  const float d = 30.0f;
  Scene scene = wall_at(d);
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  LidarParams p = narrow(400, 50, 1.2, -0.5, 0.5);
  p.noise = {0.05, 0.02, 0.0, 0.0};
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  const Frame f = scan(scene, world, lidar, 1).at(0);
  const auto elev = lidar->channel_elevations();
  double sr = 0, sr2 = 0, si = 0, si2 = 0;
  const int n = int(p.columns * p.channels);
  for (uint32_t ch = 0; ch < p.channels; ++ch)
    for (uint32_t c = 0; c < p.columns; ++c) {
      const double cosine = std::cos(elev[ch]) * std::cos(azimuth(p, c));
      const double er = f.find("range")->at(c, ch) - d / cosine, ei = f.find("intensity")->at(c, ch) - cosine;
      sr += er, sr2 += er * er, si += ei, si2 += ei * ei;
    }
  // 20000 beams: the standard error of a measured sigma is 0.5 %.
  CHECK(std::sqrt(sr2 / n - (sr / n) * (sr / n)) == doctest::Approx(0.05).epsilon(0.03));
  CHECK(std::sqrt(si2 / n - (si / n) * (si / n)) == doctest::Approx(0.02).epsilon(0.03));
  CHECK(std::abs(sr / n) < 4 * 0.05 / std::sqrt(n));

  World w2;
  const BodyId b2 = w2.add_kinematic(Pose{}, ConstantVelocity{});
  auto again = std::make_shared<Lidar>("l", Mount{b2, Pose{}}, SensorTiming{.rate = 10}, p);
  const Frame g = scan(scene, w2, again, 1).at(0);
  CHECK(std::ranges::equal(g.find("range")->floats(), f.find("range")->floats()));  // same seed: identical
}

namespace {
// The report's Figure 4.5 set-up: a beam (3 mrad) at a near wall at 50 m
// whose edge sits `offset` metres to the side of the beam axis (the wall
// covers y > offset), and a far wall at 60 m behind it. Perfect reflectors.
Frame walls_frame(uint32_t radius, ReturnMode mode, double offset) {
  Scene scene;
  const MeshId near_mesh = scene.add_mesh(slab({0.5f, 50, 50}, 1.0f), "near");
  const MeshId far_mesh = scene.add_mesh(slab({0.5f, 100, 100}, 1.0f), "far");
  scene.add_instance(near_mesh, Eigen::Affine3f(Eigen::Translation3f(50.5f, float(offset) + 50, 0)));
  scene.add_instance(far_mesh, Eigen::Affine3f(Eigen::Translation3f(60.5f, 0, 0)));
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  LidarParams p = narrow(1, 1, 0.01, 0, 0);
  p.sample_radius = radius;
  p.h_divergence = p.v_divergence = 3e-3;
  p.return_mode = mode;
  auto lidar = std::make_shared<Lidar>("beam", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  return scan(scene, world, lidar, 1).at(0);
}
}  // namespace

TEST_CASE("lidar: the two-wall experiment of report Figure 4.5 (1, 9, 81 samples, strongest return)") {
  std::vector<double> switches;
  for (uint32_t radius : {1u, 2u, 5u}) {
    CAPTURE(radius);
    double min_intensity = 1.0, switch_at = NAN;
    double previous = 0;
    for (int i = 0; i <= 40; ++i) {
      const double offset = -0.1 + 0.005 * i;  // spot half-width at 50 m: 0.075 m
      const Frame f = walls_frame(radius, ReturnMode::Strongest, offset);
      const float range = f.find("range")->at(0, 0), intensity = f.find("intensity")->at(0, 0);
      CHECK((std::abs(range - 50) < 0.01 || std::abs(range - 60) < 0.01));
      min_intensity = std::min(min_intensity, double(intensity));
      if (i > 0 && previous < 55 && range > 55) switch_at = offset;
      previous = range;
    }
    const double expected = radius == 1 ? 1.0 : radius == 2 ? 2.0 / 3.0 : 5.0 / 9.0;
    CHECK(min_intensity == doctest::Approx(expected).epsilon(1e-4));
    // The edge crosses the beam axis between the offsets 0 and 0.005 m.
    CHECK(switch_at > -1e-9);
    CHECK(switch_at < 0.005 + 1e-9);
    switches.push_back(switch_at);
  }
  CHECK(switches[0] == switches[1]);  // the range switches at the same offset for all three
  CHECK(switches[1] == switches[2]);
}

TEST_CASE("lidar: return modes against hand-computed echoes") {
  // 81 samples, the wall edge 0.01 m left of the axis: 5 of 9 sample columns
  // (u = 0.11 .. 0.89 of the half-width) see the near wall, 4 the far wall.
  const double offset = -0.01;
  const Frame strongest = walls_frame(5, ReturnMode::Strongest, offset);
  CHECK(strongest.find("range")->at(0, 0) == doctest::Approx(50).epsilon(1e-5));
  CHECK(strongest.find("intensity")->at(0, 0) == doctest::Approx(5.0 / 9).epsilon(1e-4));
  CHECK(walls_frame(5, ReturnMode::First, offset).find("range")->at(0, 0) == doctest::Approx(50).epsilon(1e-5));
  const Frame last = walls_frame(5, ReturnMode::Last, offset);
  CHECK(last.find("range")->at(0, 0) == doctest::Approx(60).epsilon(1e-5));
  CHECK(last.find("intensity")->at(0, 0) == doctest::Approx(4.0 / 9).epsilon(1e-4));
  const Frame mean = walls_frame(5, ReturnMode::Mean, offset);
  CHECK(mean.find("range")->at(0, 0) == doctest::Approx(50 * 5.0 / 9 + 60 * 4.0 / 9).epsilon(1e-4));
  CHECK(mean.find("intensity")->at(0, 0) == doctest::Approx(1.0).epsilon(1e-4));
  const Frame dual = walls_frame(5, ReturnMode::Dual, offset);
  CHECK(dual.find("range")->components == 2);
  CHECK(dual.find("range")->at(0, 0, 0) == doctest::Approx(50).epsilon(1e-5));  // strongest
  CHECK(dual.find("range")->at(0, 0, 1) == doctest::Approx(60).epsilon(1e-5));  // last
  // Edge to the right: the far wall is strongest and last; dual adds the near one.
  const Frame dual2 = walls_frame(5, ReturnMode::Dual, 0.01);
  CHECK(dual2.find("range")->at(0, 0, 0) == doctest::Approx(60).epsilon(1e-5));
  CHECK(dual2.find("intensity")->at(0, 0, 0) == doctest::Approx(5.0 / 9).epsilon(1e-4));
  CHECK(dual2.find("range")->at(0, 0, 1) == doctest::Approx(50).epsilon(1e-5));
  // One wall only: dual reports a single return.
  const Frame single = walls_frame(5, ReturnMode::Dual, -0.2);
  CHECK(single.find("range")->at(0, 0, 0) == doctest::Approx(50).epsilon(1e-5));
  CHECK(std::isnan(single.find("range")->at(0, 0, 1)));
  CHECK(lidar_points(single).size() == 1);
}

TEST_CASE("lidar: beams that miss give no point; min and max range are respected") {
  Scene scene = wall_at(30.0f);
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  LidarParams p = narrow(36, 2, 2 * M_PI, 0, 0);  // all around: only the front half sees the wall
  auto all_round = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  const auto pts = lidar_points(scan(scene, world, all_round, 1).at(0));
  CHECK(!pts.empty());
  for (const auto& pt : pts) CHECK(pt.x > 29.99f);
  CHECK(pts.size() < 36 * 2 / 2 + 1);
  p = narrow(8, 1, 0.2, 0, 0);
  p.max_range = 25;
  World w2;
  const BodyId b2 = w2.add_kinematic(Pose{}, ConstantVelocity{});
  // Every beam is there, none valid (lidar_points throws for a frame without beams).
  auto no_return = [](const Frame& f) {
    CHECK(f.find("points")->width == 8);
    return lidar_points(f).empty();
  };
  CHECK(no_return(scan(scene, w2, std::make_shared<Lidar>("far", Mount{b2, Pose{}}, SensorTiming{.rate = 10}, p), 1).at(0)));
  p.max_range = 100;
  p.min_range = 40;  // the wall is inside the dead zone: it blocks without a return
  World w3;
  const BodyId b3 = w3.add_kinematic(Pose{}, ConstantVelocity{});
  CHECK(no_return(scan(scene, w3, std::make_shared<Lidar>("near", Mount{b3, Pose{}}, SensorTiming{.rate = 10}, p), 1).at(0)));
}

TEST_CASE("lidar: lidar_points rejects frames that are not lidar frames") {
  Frame none;
  CHECK_THROWS_WITH_AS(lidar_points(none), doctest::Contains("no 'points' channel"), Error);
  Frame wrong;
  wrong.channels.push_back(Channel{"points", 4, 1, 3, std::vector<float>(12, 1.0f)});
  CHECK_THROWS_AS(lidar_points(wrong), Error);
  Frame short_values;  // a Channel refuses the wrong count itself; a user may still reshape one
  short_values.channels.push_back(Channel{"points", 1, 1, SCL_LIDAR_POINT_FLOATS, std::vector<float>(8, 1.0f)});
  short_values.channels.back().width = 4;
  CHECK_THROWS_AS(lidar_points(short_values), Error);
  Frame typed;  // the right shape, but not floats
  typed.channels.push_back(Channel("points", ElementType::UInt32, 4, 1, SCL_LIDAR_POINT_FLOATS));
  CHECK_THROWS_AS(lidar_points(typed), Error);
}

TEST_CASE("lidar: each point's intensity, ring, time, return index and valid flag follow the documented layout") {
  // Dual returns over a wall that the back half of the scan misses, with a
  // window: the five floats the host adds to the device's x, y, z.
  Scene scene = wall_at(25.0f);
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  LidarParams p = narrow(24, 3, 2 * M_PI, -0.1, 0.1);
  p.return_mode = ReturnMode::Dual;
  const double w = 0.06;
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10, .window = w}, p);
  const Frame f = scan(scene, world, lidar, 1).at(0);
  std::vector<std::string> names;
  for (const Channel& c : f.channels) names.push_back(c.name);
  CHECK(names == std::vector<std::string>{"range", "intensity", "instance", "class", "points"});
  const Channel& points = *f.find("points");
  const Channel& range = *f.find("range");
  const Channel& intensity = *f.find("intensity");
  REQUIRE(points.width == 24 * 3 * 2);
  REQUIRE(points.components == SCL_LIDAR_POINT_FLOATS);
  size_t valid = 0, o = 0;
  for (uint32_t ch = 0; ch < 3; ++ch)
    for (uint32_t c = 0; c < 24; ++c)
      for (uint32_t k = 0; k < 2; ++k, ++o) {
        const float* pt = points.floats().data() + o * SCL_LIDAR_POINT_FLOATS;
        const bool has = !std::isnan(range.floats()[o]);
        valid += has;
        CHECK(pt[3] == intensity.floats()[o]);
        CHECK(pt[4] == float(ch));
        CHECK(pt[5] == doctest::Approx(w * c / 24).epsilon(1e-6));
        CHECK(pt[6] == float(k));
        CHECK(pt[7] == (has ? 1.0f : 0.0f));
        CHECK(std::isnan(pt[0]) == !has);
        if (has) CHECK(std::sqrt(pt[0] * pt[0] + pt[1] * pt[1] + pt[2] * pt[2]) == doctest::Approx(range.floats()[o]).epsilon(1e-5));
      }
  CHECK(valid > 0);
  CHECK(valid < 24 * 3);  // the back half misses, and one wall gives no second return
  CHECK(lidar_points(f).size() == valid);
}

TEST_CASE("lidar: a downloaded frame without the device's x, y, z is refused by name") {
  Lidar lidar("roof", Mount{}, SensorTiming{}, narrow(4, 1, 0.1, 0, 0));
  Frame f;
  f.sequence = 7;
  f.channels.push_back(Channel("range", 4, 1, 1, std::vector<float>(4, 1.0f)));
  f.channels.push_back(Channel("intensity", 4, 1, 1, std::vector<float>(4, 1.0f)));
  CHECK_THROWS_WITH_AS(lidar.assemble(f, FilterContext{}), doctest::Contains("lidar 'roof' frame 7"), Error);
  f.channels.push_back(Channel("xyz", 4, 1, 2, std::vector<float>(8, 1.0f)));  // 2, not 3, floats a point
  CHECK_THROWS_WITH_AS(lidar.assemble(f, FilterContext{}), doctest::Contains("'xyz' channel is not 12 floats"), Error);
  f.channels.back() = Channel("xyz", 4, 1, 3, std::vector<float>(12, 1.0f));
  lidar.assemble(f, FilterContext{});
  CHECK(f.find("xyz") == nullptr);
  CHECK(f.find("points")->size() == 4 * SCL_LIDAR_POINT_FLOATS);
}

TEST_CASE("lidar: a rolling scan moving at v sees the wall shift by v w i / W across columns") {
  const float d = 20.0f;
  Scene scene = wall_at(d);
  World world;
  const double v = 10.0, w = 0.08;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{{v, 0, 0}, {0, 0, 0}});
  LidarParams p = narrow(40, 1, 0.02, 0, 0);
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10, .window = w}, p);
  const Frame f = scan(scene, world, lidar, 1).at(0);
  const auto pts = lidar_points(f);
  REQUIRE(pts.size() == 40);
  for (uint32_t i = 0; i < 40; ++i) {
    const double shift = v * w * i / 40;
    CHECK(pts[i].time == doctest::Approx(w * i / 40));
    CHECK(pts[i].x == doctest::Approx(d - shift).epsilon(1e-5));
  }
}

TEST_CASE("lidar: impossible parameters are rejected with sensorcl::Error") {
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  Scene scene = wall_at(10);
  auto bad = [&](auto edit) {
    LidarParams p = vlp16();
    edit(p);
    SensorManager m(scene, world, test::devices());
    CHECK_THROWS_AS(m.add_sensor(std::make_shared<Lidar>("bad", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p)),
                    Error);
  };
  bad([](LidarParams& p) { p.channels = 0; });
  bad([](LidarParams& p) { p.columns = 0; });
  bad([](LidarParams& p) { p.sample_radius = 0; });
  bad([](LidarParams& p) { p.hfov = 0; });
  bad([](LidarParams& p) { p.hfov = 7.0; });
  bad([](LidarParams& p) { p.min_range = 50, p.max_range = 10; });
  bad([](LidarParams& p) { p.h_divergence = -1e-3; });
  bad([](LidarParams& p) { p.noise.range = -0.1; });
  bad([](LidarParams& p) { p.elevations.pop_back(); });
}

TEST_CASE("lidar: a frame too large for the kernels (10^10 beams) is refused by name and size before allocating") {
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  Scene scene = wall_at(10);
  LidarParams p = vlp16();
  p.columns = 100000;
  p.channels = 100000;
  p.elevations.clear();
  SensorManager m(scene, world, test::devices());
  std::string message;
  try {
    m.add_sensor(std::make_shared<Lidar>("huge", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p));
  } catch (const Error& e) {
    message = e.what();
  }
  CAPTURE(message);
  CHECK(message.find("lidar 'huge'") != std::string::npos);
  CHECK(message.find("10000000000 sample rays per frame") != std::string::npos);
  // Just above and well below the limit of 2^31 - 1 values.
  p.columns = 65536;
  p.channels = 4096;  // 2^28 beams x 8 point floats = 2^31: refused too
  CHECK_THROWS_AS(m.add_sensor(std::make_shared<Lidar>("big", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p)), Error);
  p.channels = 256;  // 2^24 beams x 8 floats: fine (not rendered here)
  CHECK_NOTHROW(m.add_sensor(std::make_shared<Lidar>("ok", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p)));
}

TEST_CASE("lidar: a rolling scan meets a moving instance at its pose of each column's moment") {
  const float d = 20.0f;
  Scene scene = wall_at(d);
  World world;
  // Spinning fast enough that the face turns by 0.4 rad over the window: its
  // normal at the window's start would be off by up to 0.07 in intensity.
  const double v = 12.0, w = 0.08, spin = 5.0;
  const BodyId still = world.add_kinematic(Pose{}, ConstantVelocity{});
  // The wall (origin at its centre, 0.5 m behind its face) moves away and yaws slowly.
  Pose wall_start;
  wall_start.position = {d + 0.5, 0, 0};
  const BodyId mover = world.add_kinematic(wall_start, ConstantVelocity{{v, 0, 0}, {0, 0, spin}});
  LidarParams p = narrow(40, 1, 0.02, 0, 0);
  auto lidar = std::make_shared<Lidar>("l", Mount{still, Pose{}}, SensorTiming{.rate = 10, .window = w}, p);
  SensorManager manager(scene, world, test::devices());
  manager.attach_instance(0, mover, Pose{});  // instance transform := body pose
  manager.add_sensor(lidar);
  for (int i = 0; i < 10; ++i) {
    world.step(0.01);
    manager.update();
  }
  manager.flush();
  const auto frame = lidar->output().pop();
  REQUIRE(frame);
  const auto pts = lidar_points(*frame);
  REQUIRE(pts.size() == 40);
  for (uint32_t i = 0; i < 40; ++i) {
    // The window's rotation is normalised-lerped (kernels/pose.h): the yaw at
    // fraction f of a turn by T is 2 atan2(f sin(T/2), 1 - f + f cos(T/2)).
    const double f = i / 40.0, tau = w * f, half = 0.5 * spin * w, az = azimuth(p, i);
    const double yaw = 2 * std::atan2(f * std::sin(half), 1 - f + f * std::cos(half));
    // The face is the plane through the wall centre's -x side, normal rotated by yaw.
    const double cx = d + 0.5 + v * tau;
    const double nx = std::cos(yaw), ny = std::sin(yaw);
    const double range = (cx * nx - 0.5) / (std::cos(az) * nx + std::sin(az) * ny);
    CAPTURE(i);
    CHECK(pts[i].x == doctest::Approx(range * std::cos(az)).epsilon(1e-4));
    // Reflectance 1, one sample per beam, no falloff: intensity = cos(incidence)
    // against the face's normal at the column's moment.
    CHECK(pts[i].intensity == doctest::Approx(std::cos(az - yaw)).epsilon(1e-5));
  }
}

TEST_CASE("lidar: elliptical beams keep the grid cells inside the ellipse; a Gaussian profile keeps the power") {
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  LidarParams p = narrow(4, 1, 0.1, 0, 0);
  p.sample_radius = 3;  // 5 x 5 cell centres at -0.8 .. 0.8 half-widths
  p.h_divergence = p.v_divergence = 3e-3;
  p.beam_shape = BeamShape::Elliptical;
  p.beam_sigma = 0.5;
  auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  CHECK(lidar->samples_per_beam() == 21);  // the four corners (0.8, 0.8) fall outside
  const Frame f = scan(wall_at(10.0f, 0.6f), world, lidar, 1).at(0);
  for (uint32_t c = 0; c < 4; ++c)  // the whole beam on one wall: reflectance x cos, whatever the profile
    CHECK(f.find("intensity")->at(c, 0) == doctest::Approx(0.6 * std::cos(azimuth(p, c))).epsilon(1e-4));
}

TEST_CASE("lidar: on a mesh with vertex normals the incidence is against the interpolated normal") {
  // Vertex normals tilted 20 degrees: the face normal would read |d_x| instead.
  const test::SmoothTriangle triangle(10.0, 20.0 * M_PI / 180.0);
  Scene scene;
  scene.add_instance(scene.add_mesh(triangle.mesh, "smooth"));
  World world;
  const BodyId still = world.add_kinematic(Pose{}, ConstantVelocity{});
  auto lidar = std::make_shared<Lidar>("l", Mount{still, Pose{}}, SensorTiming{.rate = 10},
                                       narrow(15, 9, 1.0, -0.4, 0.4));
  const auto frames = scan(scene, world, lidar, 1);
  REQUIRE(frames.size() == 1);
  int checked = 0;
  double largest_tilt_effect = 0;
  for (const LidarPoint& pt : lidar_points(frames[0])) {
    const Eigen::Vector3d p(pt.x, pt.y, pt.z), d = p.normalized();
    const auto n = triangle.normal_at(p);
    if (!n) continue;
    CAPTURE(p.transpose());
    CHECK(pt.intensity == doctest::Approx(std::abs(n->dot(d))).epsilon(1e-5));
    largest_tilt_effect = std::max(largest_tilt_effect, std::abs(std::abs(n->dot(d)) - std::abs(d.x())));
    ++checked;
  }
  CHECK(checked > 40);
  CHECK(largest_tilt_effect > 0.05);  // the test can tell the two normals apart
}

TEST_CASE("lidar: with angle noise each column keeps its direction's azimuth (both scan directions)") {
  // The noisy-angle path recomputes the azimuth on the device: it must turn
  // the same way as the host's column table.
  Scene scene = wall_at(20.0f);
  for (ScanDirection dir : {ScanDirection::Clockwise, ScanDirection::Anticlockwise}) {
    CAPTURE(int(dir));
    World world;
    const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
    LidarParams p = narrow(21, 1, 1.0, 0, 0);
    p.scan_direction = dir;
    p.noise.azimuth = 1e-4;
    p.noise.elevation = 1e-4;
    auto lidar = std::make_shared<Lidar>("l", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
    const auto pts = lidar_points(scan(scene, world, lidar, 1).at(0));
    REQUIRE(pts.size() == 21);
    for (uint32_t i = 0; i < 21; ++i) CHECK(std::abs(std::atan2(pts[i].y, pts[i].x) - azimuth(p, i)) < 1e-3);
  }
}
