// RadarClusters (DBSCAN over a radar's detections) against hand-worked
// answers: groups found, noise left out, a velocity gap splitting objects
// that touch in space, members' means and extents, the majority instance;
// then on a radar's own frames, two cars seen as two objects where they stand.
#include <doctest/doctest.h>

#include <cmath>
#include <sstream>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/radar_types.h"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/radar.hpp"
#include "sensorcl/sensors/radar_clusters.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

constexpr double kDeg = M_PI / 180.0;

struct Det {
  float x, y, v;
  uint32_t instance;
  bool valid = true;
};

// A radar-like frame: one element per Det (z 0, RCS 0 dBsm), ids beside.
Frame frame_of(const std::vector<Det>& dets) {
  Frame f;
  Channel d("detections", ElementType::Float32, uint32_t(dets.size()), 1, SCL_RADAR_DETECTION_FLOATS);
  Channel instance("instance", ElementType::UInt32, uint32_t(dets.size()), 1, 1);
  for (size_t i = 0; i < dets.size(); ++i) {
    float* v = &d.floats()[i * SCL_RADAR_DETECTION_FLOATS];
    const Det& e = dets[i];
    const float row[SCL_RADAR_DETECTION_FLOATS] = {e.x, e.y, 0, std::hypot(e.x, e.y), std::atan2(e.y, e.x), 0, e.v,
                                                   0, 20, e.valid ? 1.0f : 0.0f};
    std::copy(row, row + SCL_RADAR_DETECTION_FLOATS, v);
    instance.values<uint32_t>()[i] = e.instance;
  }
  f.channels.push_back(std::move(d));
  f.channels.push_back(std::move(instance));
  return f;
}

std::vector<RadarObject> cluster(Frame& f, RadarClusterParams p) {
  RadarClusters(p).apply(f, FilterContext{});
  return radar_objects(f);
}

}  // namespace

TEST_CASE("radar clusters: DBSCAN finds the groups, leaves noise out, and a velocity gap splits touching objects") {
  // Group A: 3 points 1 m apart along y at x = 10 (instance 4, one from 7);
  // group B: 2 points at x = 20; a lone point; an invalid element on group A.
  const std::vector<Det> dets = {{10, 0, -5, 4}, {10, 1, -5, 4}, {30, 30, 0, 9},  {20, 0, 2, 5},
                                 {10, 2, -5, 7}, {20, 1, 2, 5},  {10, 0.5f, -5, 4, false}};
  Frame f = frame_of(dets);
  const auto objects = cluster(f, {.eps = 1.5, .min_points = 2, .velocity_weight = 0.5});
  REQUIRE(objects.size() == 2);
  CHECK(objects[0].x == doctest::Approx(10));
  CHECK(objects[0].y == doctest::Approx(1));
  CHECK(objects[0].radial_velocity == doctest::Approx(-5));
  CHECK(objects[0].members == 3);
  CHECK(objects[0].extent == doctest::Approx(1));
  CHECK(objects[0].range == doctest::Approx(std::hypot(10.0, 1.0)));
  CHECK(objects[0].azimuth == doctest::Approx(std::atan2(1.0, 10.0)));
  CHECK(objects[0].rcs_dbsm == doctest::Approx(10 * std::log10(3.0)));  // three 1 m^2 members
  CHECK(objects[0].instance == 4);                                        // two votes to one
  CHECK(objects[1].x == doctest::Approx(20));
  CHECK(objects[1].y == doctest::Approx(0.5));
  CHECK(objects[1].members == 2);
  CHECK(objects[1].instance == 5);
  const auto labels = f.channel("cluster").values<uint32_t>();
  const std::vector<uint32_t> expected = {0, 0, kNoId, 1, 0, 1, kNoId};
  CHECK(std::vector<uint32_t>(labels.begin(), labels.end()) == expected);

  // Only chains through core points join: with min_points 3 the end points of
  // A are border points of the middle one, and B (2 points) is noise.
  Frame g = frame_of(dets);
  const auto strict = cluster(g, {.eps = 1.5, .min_points = 3, .velocity_weight = 0.5});
  REQUIRE(strict.size() == 1);
  CHECK(strict[0].members == 3);

  // Two objects side by side (1 m apart), one parked and one at 6 m/s: the
  // weight 0.5 s turns 6 m/s into 3 m, beyond eps; weight 0 merges them.
  const std::vector<Det> side = {{15, 0, 0, 1}, {15, 0.8f, 0, 1}, {15, 1.8f, -6, 2}, {15, 2.6f, -6, 2}};
  Frame h = frame_of(side), k = frame_of(side);
  const auto split = cluster(h, {.eps = 1.5, .min_points = 2, .velocity_weight = 0.5});
  REQUIRE(split.size() == 2);
  CHECK(split[0].instance == 1);
  CHECK(split[1].instance == 2);
  CHECK(split[1].radial_velocity == doctest::Approx(-6));
  CHECK(cluster(k, {.eps = 1.5, .min_points = 2, .velocity_weight = 0}).size() == 1);

  // No detections: no objects, and the channels are still there.
  Frame empty = frame_of({{1, 1, 0, 0, false}});
  CHECK(cluster(empty, {}).empty());
  CHECK(empty.find("objects") != nullptr);
}

TEST_CASE("radar clusters: bad parameters and frames that are not a radar's are errors") {
  CHECK_THROWS_AS(RadarClusters({.eps = 0}), Error);
  CHECK_THROWS_AS(RadarClusters({.eps = 1, .min_points = 0}), Error);
  CHECK_THROWS_AS(RadarClusters({.eps = 1, .min_points = 2, .velocity_weight = -1}), Error);
  CHECK_THROWS_AS(RadarClusters({.eps = NAN}), Error);
  Frame camera;
  camera.channels.emplace_back("color", ElementType::Float32, 4, 4, 3);
  CHECK_THROWS_AS(RadarClusters().apply(camera, FilterContext{}), Error);
  CHECK_THROWS_AS(radar_objects(camera), Error);
}

TEST_CASE("radar clusters: a radar's frames give one object per car, where the car stands") {
  // Two 4.5 x 1.8 m boxes ("cars") side-on 25 m ahead, 8 m either side of
  // boresight; 2-degree bins put several detections on each.
  Scene scene;
  const Mesh car = make_box(Eigen::Vector3f(0.9f, 2.25f, 0.75f));  // half extents
  const MeshId mesh = scene.add_mesh(car, "car");
  const InstanceId left = scene.add_instance(mesh, Eigen::Affine3f(Eigen::Translation3f(25.9f, 8, 0)), 0, 3);
  const InstanceId right = scene.add_instance(mesh, Eigen::Affine3f(Eigen::Translation3f(25.9f, -8, 0)), 0, 3);
  RadarParams p;
  p.hfov = 60 * kDeg;
  p.azimuth_resolution = 2 * kDeg;
  p.vfov = 10 * kDeg;
  p.reference_range = 200;
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  auto radar = std::make_shared<Radar>("radar", Mount{body, Pose{}}, SensorTiming{.rate = 10}, p);
  radar->add_filter(std::make_shared<RadarClusters>(RadarClusterParams{.eps = 1.5, .min_points = 2}));
  SensorManager manager(scene, world, test::devices(), {.seed = 1});
  manager.add_sensor(radar);
  for (int i = 0; i < 10; ++i) {
    world.step(0.01);
    manager.update();
  }
  manager.flush();
  const auto frame = radar->output().pop();
  REQUIRE(frame);
  const auto detections = radar_detections(*frame);
  const auto objects = radar_objects(*frame);
  MESSAGE(detections.size() << " detections, " << objects.size() << " objects");
  REQUIRE(objects.size() == 2);
  // The named offsets (kernels/radar_types.h, RadarObjectField) agree with
  // the units each channel declares, component by component.
  const auto unit_of = [](const Channel& c, uint32_t k) {
    std::vector<std::string> units;
    std::stringstream list(c.unit);
    for (std::string u; std::getline(list, u, ',');) units.push_back(u);
    REQUIRE(units.size() == c.components);
    return units.at(k);
  };
  const Channel& det = frame->channel("detections");
  CHECK(unit_of(det, SCL_RADAR_DET_Z) == "m");
  CHECK(unit_of(det, SCL_RADAR_DET_RANGE) == "m");
  CHECK(unit_of(det, SCL_RADAR_DET_ELEVATION) == "rad");
  CHECK(unit_of(det, SCL_RADAR_DET_VELOCITY) == "m/s");
  CHECK(unit_of(det, SCL_RADAR_DET_RCS) == "dBsm");
  CHECK(unit_of(det, SCL_RADAR_DET_SNR) == "dB");
  CHECK(unit_of(det, SCL_RADAR_DET_VALID) == "1");
  const Channel& obj = frame->channel("objects");
  CHECK(unit_of(obj, kObjectAzimuth) == "rad");
  CHECK(unit_of(obj, kObjectVelocity) == "m/s");
  CHECK(unit_of(obj, kObjectRcs) == "dBsm");
  CHECK(unit_of(obj, kObjectExtent) == "m");
  CHECK(unit_of(obj, kObjectMembers) == "1");
  // Each detection names its element: the range stored there is its own,
  // and the cluster label there is that of an object found.
  const Channel& cluster = frame->channel("cluster");
  for (const RadarDetection& d : detections) {
    CHECK(det.floats()[size_t(d.element) * SCL_RADAR_DETECTION_FLOATS + SCL_RADAR_DET_RANGE] == d.range);
    const uint32_t label = cluster.values<uint32_t>()[d.element];
    CHECK((label == kNoId || label < objects.size()));
  }
  for (const RadarObject& o : objects) {
    const InstanceId expect = o.y > 0 ? left : right;
    CHECK(o.instance == expect);
    CHECK(o.x == doctest::Approx(25).epsilon(0.03));               // the near face
    CHECK(std::abs(o.y) == doctest::Approx(8).epsilon(0.15));      // within the car's length
    CHECK(o.members >= 3);
    CHECK(o.extent <= std::hypot(4.5, 1.8) + p.range_resolution());  // members lie on the car: within its diagonal
    CHECK(std::abs(o.radial_velocity) <= p.velocity_resolution());
  }
  CHECK(objects[0].members + objects[1].members <= detections.size());
}
