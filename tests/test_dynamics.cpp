// The dynamics layer against analytic answers: free fall, constant and
// prescribed motion, the kinematic bicycle, torque-free rigid rotation, and
// torques from offset forces.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/engine/base/error.hpp"

using namespace sensorcl;
using Eigen::AngleAxisd;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

constexpr double pi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Quaterniond yaw(double angle) { return Quaterniond(AngleAxisd(angle, Vector3d::UnitZ())); }

double kinetic_energy(const World& w, BodyId id, const Matrix3d& inertia_body) {
  const BodyState s = w.state(id);
  const Matrix3d r = s.pose.orientation.toRotationMatrix();
  return 0.5 * s.angular_velocity.dot(r * inertia_body * r.transpose() * s.angular_velocity);
}

Vector3d angular_momentum(const World& w, BodyId id, const Matrix3d& inertia_body) {
  const BodyState s = w.state(id);
  const Matrix3d r = s.pose.orientation.toRotationMatrix();
  return r * inertia_body * r.transpose() * s.angular_velocity;
}

// Radius of the circle through three points (circumradius).
double circumradius(const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
  return ab * bc * ca / (2 * (b - a).cross(c - a).norm());
}

}  // namespace

TEST_CASE("dynamics: free fall is z0 - g t^2/2 minus the symplectic Euler error g dt t/2") {
  // Symplectic Euler under constant g: v_n = -g n dt exactly, and
  // z_n = z0 - g dt^2 (1 + ... + n) = z0 - g t^2/2 - g dt t/2 with t = n dt.
  // So the error against the analytic z(t) is exactly g dt t/2.
  const double g = 9.81, dt = 0.01, z0 = 100;
  World world;
  RigidBodyParams p;
  p.initial.pose.position = {1, 2, z0};
  const BodyId id = world.add_body(p);
  for (int n = 1; n <= 200; ++n) {
    world.step(dt);
    const double t = n * dt;
    const BodyState s = world.state(id);
    CHECK(std::abs(s.pose.position.z() - (z0 - g * t * t / 2 - g * dt * t / 2)) < 1e-9);
    CHECK(std::abs(s.linear_velocity.z() + g * t) < 1e-9);
    CHECK(s.pose.position.head<2>() == Eigen::Vector2d(1, 2));
  }
  CHECK(world.time() == doctest::Approx(2.0));
  // The stored acceleration is kinematic: gravity itself, so an IMU computing
  // a - g reads zero specific force in free fall.
  CHECK((world.state(id).linear_acceleration - world.gravity()).norm() < 1e-15);
  CHECK(world.state(id).angular_acceleration.norm() == 0);
}

TEST_CASE("dynamics: a fixed body never moves") {
  World world;
  RigidBodyParams p;
  p.fixed = true;
  p.initial.pose.position = {3, -1, 2};
  p.initial.pose.orientation = yaw(0.4);
  p.initial.linear_velocity = {5, 0, 0};  // ignored: fixed bodies are at rest
  p.initial.angular_velocity = {0, 0, 1};
  const BodyId id = world.add_body(p);
  CHECK(world.kind(id) == BodyKind::fixed);
  for (int i = 0; i < 100; ++i) {
    world.apply_force(id, {100, 200, 300}, {4, 0, 0});
    world.apply_torque(id, {1, 1, 1});
    world.step(0.01);
  }
  const BodyState s = world.state(id);
  CHECK(s.pose.position == Vector3d(3, -1, 2));
  CHECK(s.pose.orientation.coeffs() == yaw(0.4).coeffs());
  CHECK(s.linear_velocity.norm() == 0);
  CHECK(s.angular_velocity.norm() == 0);
  CHECK(s.linear_acceleration.norm() == 0);
  CHECK(s.angular_acceleration.norm() == 0);
}

TEST_CASE("dynamics: constant-velocity kinematic body is start + v t with yaw w t") {
  World world;
  world.step(0.5);  // added after time 0: motion is measured from when it was added
  const double t0 = world.time();
  Pose start;
  start.position = {1, 2, 3};
  start.orientation = yaw(0.2);
  const Vector3d v(1.5, -0.5, 0.25);
  const double w = 0.8;
  const BodyId id = world.add_kinematic(start, ConstantVelocity{v, {0, 0, w}});
  CHECK(world.kind(id) == BodyKind::constant_velocity);
  CHECK((world.state(id).pose.position - start.position).norm() == 0);
  for (int i = 0; i < 250; ++i) world.step(0.02);
  const double t = world.time() - t0;
  const BodyState s = world.state(id);
  CHECK((s.pose.position - (start.position + v * t)).norm() < 1e-12);
  CHECK(s.pose.orientation.angularDistance(yaw(0.2 + w * t)) < 1e-12);
  const Vector3d x = s.pose.orientation * Vector3d::UnitX();
  CHECK(std::remainder(std::atan2(x.y(), x.x()) - (0.2 + w * t), 2 * pi) == doctest::Approx(0).scale(1e-12));
  CHECK((s.linear_velocity - v).norm() == 0);
  CHECK((s.angular_velocity - Vector3d(0, 0, w)).norm() == 0);
  CHECK(s.linear_acceleration.norm() == 0);
  CHECK(s.angular_acceleration.norm() == 0);
}

TEST_CASE("dynamics: trajectory body on a circle has speed R w and centripetal R w^2") {
  // A body on a circle of radius R at rate w, facing along its velocity, so it
  // also turns at w about z.
  const double radius = 7.5, w = 1.3, phase = 0.4;
  const Vector3d centre(10, -20, 2);
  const Trajectory circle = [=](double t) {
    const double a = phase + w * t;
    Pose p;
    p.position = centre + radius * Vector3d(std::cos(a), std::sin(a), 0);
    p.orientation = yaw(a + pi / 2);
    return p;
  };
  World world;
  const BodyId id = world.add_kinematic(circle);
  CHECK(world.kind(id) == BodyKind::trajectory);
  for (int i = 0; i <= 100; ++i) {
    const BodyState s = world.state(id);
    const Pose expected = circle(world.time());
    CHECK((s.pose.position - expected.position).norm() == 0);
    CHECK(s.pose.orientation.angularDistance(expected.orientation) < 1e-15);
    const Vector3d radial = s.pose.position - centre;
    CHECK(std::abs(s.linear_velocity.norm() / (radius * w) - 1) < 1e-5);
    CHECK(std::abs(s.linear_velocity.dot(radial)) < 1e-5 * radius * radius * w);
    const Vector3d centripetal = -w * w * radial;  // R w^2 towards the centre
    CHECK((s.linear_acceleration - centripetal).norm() < 1e-5 * radius * w * w);
    CHECK((s.angular_velocity - Vector3d(0, 0, w)).norm() < 1e-5 * w);
    CHECK(s.angular_acceleration.norm() < 1e-4);
    world.step(0.037);
  }
}

TEST_CASE("dynamics: vehicle with constant steering drives a circle of radius L/tan(delta)") {
  const BicycleParams params{2.7, 0.6};
  const double speed = 10, steer = 0.3;
  const double radius = params.wheelbase / std::tan(steer);
  const double loop_time = 2 * pi * radius / speed;
  const int steps = 1000;
  const double dt = loop_time / steps;  // a whole number of steps per loop
  Pose start;
  start.position = {5, 6, 1.5};
  start.orientation = yaw(0.7);
  World world;
  const BodyId car = world.add_vehicle(start, params);
  CHECK(world.kind(car) == BodyKind::vehicle);
  world.set_vehicle_input(car, speed, steer);
  // Turning left: the centre is R to the left of the heading.
  const Vector3d centre = start.position + radius * Vector3d(-std::sin(0.7), std::cos(0.7), 0);
  Vector3d p_quarter = Vector3d::Zero(), p_half = Vector3d::Zero();
  for (int i = 1; i <= steps; ++i) {
    world.step(dt);
    const BodyState s = world.state(car);
    CHECK(std::abs((s.pose.position - centre).norm() - radius) < 1e-9);
    CHECK(s.pose.position.z() == 1.5);
    CHECK(std::abs(s.linear_velocity.norm() - speed) < 1e-12);
    CHECK(std::abs(s.angular_velocity.z() - speed / radius) < 1e-12);
    if (i == steps / 4) p_quarter = s.pose.position;
    if (i == steps / 2) p_half = s.pose.position;
    if (i > 1) {  // after the first step no input changes: pure centripetal acceleration
      CHECK(std::abs(s.linear_acceleration.norm() - speed * speed / radius) < 1e-9);
      CHECK(s.linear_acceleration.normalized().dot((centre - s.pose.position).normalized()) ==
            doctest::Approx(1).epsilon(1e-12));
      CHECK(s.angular_acceleration.norm() == 0);
    }
  }
  const BodyState end = world.state(car);
  CHECK((end.pose.position - start.position).norm() < 1e-9);
  CHECK(end.pose.orientation.angularDistance(start.orientation) < 1e-9);
  // Radius measured from the path alone.
  CHECK(circumradius(start.position, p_quarter, p_half) == doctest::Approx(radius).epsilon(1e-9));
}

TEST_CASE("dynamics: vehicle with zero steering goes straight; steering is clamped") {
  Pose start;
  start.orientation = yaw(-0.5);
  World world;
  const BodyId car = world.add_vehicle(start, BicycleParams{});
  world.set_vehicle_input(car, 12, 0);
  for (int i = 0; i < 300; ++i) world.step(0.01);
  const BodyState s = world.state(car);
  const Vector3d heading(std::cos(-0.5), std::sin(-0.5), 0);
  CHECK((s.pose.position - 12 * world.time() * heading).norm() < 1e-10);
  CHECK((s.linear_velocity - 12 * heading).norm() < 1e-12);
  CHECK(s.pose.orientation.angularDistance(start.orientation) < 1e-12);
  CHECK(s.angular_velocity.norm() == 0);
  CHECK(s.linear_acceleration.norm() < 1e-12);  // speed has been constant since the first step

  // Beyond max_steer the rate is that of max_steer.
  world.set_vehicle_input(car, 5, 10.0);
  world.step(0.01);
  CHECK(world.state(car).angular_velocity.z() == doctest::Approx(5 * std::tan(0.6) / 2.7));
  world.set_vehicle_input(car, 5, -10.0);
  world.step(0.01);
  CHECK(world.state(car).angular_velocity.z() == doctest::Approx(-5 * std::tan(0.6) / 2.7));
}

TEST_CASE("dynamics: vehicle acceleration shows a speed change") {
  World world;
  const BodyId car = world.add_vehicle(Pose{}, BicycleParams{});
  world.step(0.1);  // standing still: from here on an input is a change
  world.set_vehicle_input(car, 2, 0);
  world.step(0.1);
  CHECK((world.state(car).linear_acceleration - Vector3d(20, 0, 0)).norm() < 1e-12);
  world.step(0.1);
  CHECK(world.state(car).linear_acceleration.norm() < 1e-12);
}

TEST_CASE("dynamics: a vehicle given its input before the first step moves so from its first instant") {
  // The main job's car: 8 m/s on a 25 m circle. Its only acceleration is
  // centripetal, v^2 / R = 2.56 m/s^2, already at time 0 and at the first step.
  const BicycleParams params{};
  const double speed = 8, radius = 25, steer = std::atan(params.wheelbase / radius);
  World world;
  const BodyId car = world.add_vehicle(Pose{}, params);
  world.set_vehicle_input(car, speed, steer);
  const BodyState at_start = world.state(car);
  CHECK((at_start.linear_velocity - Vector3d(speed, 0, 0)).norm() < 1e-12);
  CHECK(at_start.angular_velocity.z() == doctest::Approx(speed / radius).epsilon(1e-12));
  CHECK((at_start.linear_acceleration - Vector3d(0, speed * speed / radius, 0)).norm() < 1e-12);
  for (int i = 0; i < 3; ++i) {
    world.step(0.01);
    const BodyState s = world.state(car);
    CHECK(s.linear_acceleration.norm() == doctest::Approx(speed * speed / radius).epsilon(1e-9));
    CHECK(s.angular_acceleration.norm() == 0);
  }
}

TEST_CASE("dynamics: torque-free spin about a principal axis keeps w and kinetic energy") {
  const Matrix3d inertia = Vector3d(1, 2, 3).asDiagonal();
  for (int axis = 0; axis < 3; ++axis) {
    CAPTURE(axis);
    World world(Vector3d::Zero());
    RigidBodyParams p;
    p.inertia = inertia;
    p.initial.pose.orientation = Quaterniond(AngleAxisd(0.3, Vector3d::Unit(axis)));  // rotated about the axis
    p.initial.angular_velocity = 2.5 * Vector3d::Unit(axis);
    const BodyId id = world.add_body(p);
    const double e0 = kinetic_energy(world, id, inertia);
    for (int i = 0; i < 5000; ++i) world.step(1e-3);
    const BodyState s = world.state(id);
    CHECK((s.angular_velocity - p.initial.angular_velocity).norm() < 1e-9);
    CHECK(std::abs(kinetic_energy(world, id, inertia) / e0 - 1) < 1e-9);
    // It has turned by w t about that axis.
    const Quaterniond expected = Quaterniond(AngleAxisd(0.3 + 2.5 * world.time(), Vector3d::Unit(axis)));
    CHECK(s.pose.orientation.angularDistance(expected) < 1e-9);
  }
}

TEST_CASE("dynamics: asymmetric body spinning off-axis keeps energy and |L| to 1e-3") {
  // Off a principal axis the gyroscopic term w x (I w) is active and w
  // precesses; the exact motion keeps both invariants. Semi-implicit Euler
  // is first order, so they drift, but slowly.
  const Matrix3d inertia = Vector3d(1, 2, 3).asDiagonal();
  World world(Vector3d::Zero());
  RigidBodyParams p;
  p.inertia = inertia;
  p.initial.pose.orientation = Quaterniond(AngleAxisd(0.5, Vector3d(1, 2, 3).normalized()));
  p.initial.angular_velocity = {1.0, 0.5, -0.7};
  const BodyId id = world.add_body(p);
  const double e0 = kinetic_energy(world, id, inertia);
  const double l0 = angular_momentum(world, id, inertia).norm();
  double max_e = 0, max_l = 0;
  for (int i = 0; i < 5000; ++i) {
    world.step(1e-3);
    max_e = std::max(max_e, std::abs(kinetic_energy(world, id, inertia) / e0 - 1));
    max_l = std::max(max_l, std::abs(angular_momentum(world, id, inertia).norm() / l0 - 1));
  }
  MESSAGE("relative drift over 5 s: energy " << max_e << ", |L| " << max_l);
  CHECK(max_e < 1e-3);
  CHECK(max_l < 1e-3);
  // The motion is non-trivial: w has changed direction noticeably.
  CHECK((world.state(id).angular_velocity - p.initial.angular_velocity).norm() > 0.1);
}

TEST_CASE("dynamics: a force at an offset produces the torque r x F") {
  World world(Vector3d::Zero());
  RigidBodyParams p;
  p.mass = 2;
  p.inertia = Vector3d(1, 2, 3).asDiagonal();
  p.initial.pose.position = {1, 1, 1};
  p.initial.pose.orientation = yaw(pi / 2);  // world inertia R I R^T = diag(2, 1, 3)
  const BodyId id = world.add_body(p);
  // F = (0, 0, 4) at r = (0, 1, 0) from the COM: torque r x F = (4, 0, 0).
  world.apply_force(id, {0, 0, 3}, {1, 2, 1});
  world.apply_force(id, {0, 0, 1}, {1, 2, 1});  // forces accumulate
  const double dt = 1e-3;
  world.step(dt);
  BodyState s = world.state(id);
  CHECK((s.linear_acceleration - Vector3d(0, 0, 2)).norm() < 1e-12);  // F/m
  CHECK((s.angular_acceleration - Vector3d(4.0 / 2, 0, 0)).norm() < 1e-12);  // I_w,xx = 2
  CHECK((s.linear_velocity - Vector3d(0, 0, 2 * dt)).norm() < 1e-15);
  CHECK((s.angular_velocity - Vector3d(2 * dt, 0, 0)).norm() < 1e-15);
  CHECK((s.pose.position - Vector3d(1, 1, 1 + 2 * dt * dt)).norm() < 1e-15);
  // Forces were used once and cleared: the next step has no acceleration.
  world.step(dt);
  s = world.state(id);
  CHECK(s.linear_acceleration.norm() == 0);
  CHECK(s.angular_acceleration.norm() < 1e-9);  // only the tiny gyroscopic term about a principal axis
  // A pure torque about world z: I_w,zz = 3.
  World w2(Vector3d::Zero());
  const BodyId b = w2.add_body(p);
  w2.apply_torque(b, {0, 0, 6});
  w2.step(dt);
  CHECK((w2.state(b).angular_acceleration - Vector3d(0, 0, 2)).norm() < 1e-12);
}

TEST_CASE("dynamics: interpolate and compose") {
  Pose a, b;
  a.position = {0, 0, 0};
  b.position = {2, 4, -6};
  b.orientation = yaw(pi / 2);
  const Pose p0 = interpolate(a, b, 0), p1 = interpolate(a, b, 1), half = interpolate(a, b, 0.5);
  CHECK((p0.position - a.position).norm() == 0);
  CHECK(p0.orientation.angularDistance(a.orientation) < 1e-15);
  CHECK((p1.position - b.position).norm() < 1e-15);
  CHECK(p1.orientation.angularDistance(b.orientation) < 1e-15);
  CHECK((half.position - Vector3d(1, 2, -3)).norm() < 1e-15);
  CHECK(half.orientation.angularDistance(yaw(pi / 4)) < 1e-15);
  // Shortest arc even when the quaternions have opposite signs.
  Pose c = b;
  c.orientation.coeffs() = -c.orientation.coeffs();
  CHECK(interpolate(a, c, 0.5).orientation.angularDistance(yaw(pi / 4)) < 1e-15);

  BodyState sa, sb;
  sa.linear_velocity = {1, 0, 0};
  sb.linear_velocity = {3, 0, 0};
  sb.angular_acceleration = {0, 0, 4};
  const BodyState sh = interpolate(sa, sb, 0.25);
  CHECK((sh.linear_velocity - Vector3d(1.5, 0, 0)).norm() < 1e-15);
  CHECK((sh.angular_acceleration - Vector3d(0, 0, 1)).norm() < 1e-15);

  // compose: a sensor 1 m ahead (body +x) of a body yawed 90 degrees at (1, 2, 3) is at (1, 3, 3).
  Pose body;
  body.position = {1, 2, 3};
  body.orientation = yaw(pi / 2);
  Pose mount;
  mount.position = {1, 0, 0};
  mount.orientation = yaw(pi / 2);
  const Pose world_mount = compose(body, mount);
  CHECK((world_mount.position - Vector3d(1, 3, 3)).norm() < 1e-15);
  CHECK(world_mount.orientation.angularDistance(yaw(pi)) < 1e-15);
}

TEST_CASE("dynamics: ExternalWorld reports the states it is given") {
  ExternalWorld world;
  CHECK(world.gravity() == Vector3d(0, 0, -9.81));
  BodyState s;
  s.pose.position = {1, 2, 3};
  s.pose.orientation = Quaterniond(2, 0, 0, 0);  // not unit: stored normalised
  const BodyId id = world.add_body(s);
  CHECK(world.body_count() == 1);
  CHECK(world.has_body(id));
  CHECK_FALSE(world.has_body(id + 1));
  CHECK(world.state(id).pose.orientation.coeffs() == Quaterniond::Identity().coeffs());
  s.linear_velocity = {0, 5, 0};
  world.set_state(id, s);
  world.set_time(0.5);
  world.set_time(0.5);  // standing still is allowed
  world.set_gravity({0, 0, -1.62});
  CHECK(world.time() == 0.5);
  CHECK(world.state(id).linear_velocity == Vector3d(0, 5, 0));
  CHECK(world.gravity() == Vector3d(0, 0, -1.62));
  const WorldView& view = world;
  CHECK(view.state(id).pose.position == Vector3d(1, 2, 3));
}

TEST_CASE("dynamics: bad input throws sensorcl::Error") {
  World world;
  const BodyId body = world.add_body(RigidBodyParams{});
  const BodyId kin = world.add_kinematic(Pose{}, ConstantVelocity{});
  const BodyId car = world.add_vehicle(Pose{}, BicycleParams{});
  CHECK(world.body_count() == 3);
  CHECK_FALSE(world.has_body(3));

  CHECK_THROWS_AS(world.step(0), Error);
  CHECK_THROWS_AS(world.step(-0.01), Error);
  CHECK_THROWS_AS(world.step(kNaN), Error);
  CHECK_THROWS_AS(world.step(std::numeric_limits<double>::infinity()), Error);
  CHECK(world.time() == 0);

  CHECK_THROWS_AS(world.state(3), Error);
  CHECK_THROWS_AS(world.apply_force(42, {1, 0, 0}, {0, 0, 0}), Error);
  CHECK_THROWS_AS(world.apply_torque(42, {1, 0, 0}), Error);
  CHECK_THROWS_AS(world.set_vehicle_input(42, 1, 0), Error);
  CHECK_THROWS_AS(world.kind(42), Error);

  CHECK_THROWS_AS(world.set_vehicle_input(body, 1, 0), Error);
  CHECK_THROWS_AS(world.set_vehicle_input(kin, 1, 0), Error);
  CHECK_THROWS_AS(world.set_vehicle_input(car, kNaN, 0), Error);
  CHECK_THROWS_AS(world.set_vehicle_input(car, 1, kNaN), Error);
  CHECK_THROWS_AS(world.apply_force(kin, {1, 0, 0}, {0, 0, 0}), Error);
  CHECK_THROWS_AS(world.apply_torque(car, {1, 0, 0}), Error);
  CHECK_THROWS_AS(world.apply_force(body, {kNaN, 0, 0}, {0, 0, 0}), Error);

  RigidBodyParams p;
  p.mass = 0;
  CHECK_THROWS_AS(world.add_body(p), Error);
  p.mass = -1;
  CHECK_THROWS_AS(world.add_body(p), Error);
  p.mass = kNaN;
  CHECK_THROWS_AS(world.add_body(p), Error);
  p.mass = 1;
  p.inertia = Vector3d(1, -1, 1).asDiagonal();
  CHECK_THROWS_AS(world.add_body(p), Error);
  p.inertia = Matrix3d::Zero();
  CHECK_THROWS_AS(world.add_body(p), Error);
  p.inertia << 1, 0.5, 0, 0, 1, 0, 0, 0, 1;  // not symmetric
  CHECK_THROWS_AS(world.add_body(p), Error);
  p.inertia = Matrix3d::Identity();
  p.initial.pose.orientation = Quaterniond(0, 0, 0, 0);
  CHECK_THROWS_AS(world.add_body(p), Error);
  CHECK(world.body_count() == 3);  // nothing was added by the failed calls

  CHECK_THROWS_AS(world.add_kinematic(Trajectory{}), Error);
  CHECK_THROWS_AS(world.add_vehicle(Pose{}, BicycleParams{0, 0.5}), Error);
  CHECK_THROWS_AS(world.add_vehicle(Pose{}, BicycleParams{2.7, 2.0}), Error);
  Pose up;
  up.orientation = Quaterniond(AngleAxisd(pi / 2, Vector3d::UnitY()));  // body +x points down
  CHECK_THROWS_AS(world.add_vehicle(up, BicycleParams{}), Error);

  CHECK_THROWS_AS(interpolate(Pose{}, Pose{}, kNaN), Error);

  ExternalWorld ext;
  const BodyId e = ext.add_body(BodyState{});
  ext.set_time(1.0);
  CHECK_THROWS_AS(ext.set_time(0.5), Error);
  CHECK_THROWS_AS(ext.set_time(kNaN), Error);
  CHECK(ext.time() == 1.0);
  CHECK_THROWS_AS(ext.state(e + 1), Error);
  CHECK_THROWS_AS(ext.set_state(e + 1, BodyState{}), Error);
  BodyState bad;
  bad.angular_velocity.x() = kNaN;
  CHECK_THROWS_AS(ext.set_state(e, bad), Error);
  CHECK_THROWS_AS(ext.set_gravity({0, 0, kNaN}), Error);
}
