#include "sensorcl/engine/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <variant>

#include <Eigen/Eigenvalues>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {

// --- Rotation helpers ---------------------------------------------------------

// Unit quaternion of the rotation vector r (axis * angle). sin(x)/x is taken
// directly: sin is accurate for tiny x, so only r = 0 needs a special case.
Quaterniond exp_map(const Vector3d& r) {
  const double angle = r.norm();
  if (angle == 0) return Quaterniond::Identity();
  const double half = 0.5 * angle;
  const Vector3d v = r * (std::sin(half) / angle);
  return Quaterniond(std::cos(half), v.x(), v.y(), v.z());
}

// Rotation vector of a unit quaternion, shortest arc (|angle| <= pi).
// atan2 keeps it accurate near both 0 and pi, where acos/asin are not.
Vector3d log_map(Quaterniond q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double n = q.vec().norm();
  if (n == 0) return Vector3d::Zero();
  return q.vec() * (2.0 * std::atan2(n, q.w()) / n);
}

Quaterniond yaw(double angle) { return Quaterniond(Eigen::AngleAxisd(angle, Vector3d::UnitZ())); }

// --- Input validation -----------------------------------------------------------

void require_finite(const Vector3d& v, const char* what, const std::string& where) {
  if (!v.allFinite()) throw Error(std::string(what) + " is not finite", where);
}

// Orientations arrive from users and other engines slightly off unit length;
// renormalising here means every stored pose is a proper rotation.
Pose checked(Pose p, const char* where) {
  check_pose(p, where);
  p.orientation.coeffs() /= p.orientation.norm();
  return p;
}

BodyState checked(BodyState s, const char* where) {
  check_state(s, where);
  s.pose.orientation.coeffs() /= s.pose.orientation.norm();
  return s;
}

double checked_s(double s) {
  if (std::isnan(s)) throw Error("interpolation parameter is NaN", "interpolate");
  return std::clamp(s, 0.0, 1.0);
}

// Symmetric positive definite, with a relative tolerance on symmetry because
// inertias computed from meshes carry rounding.
Matrix3d checked_inertia(const Matrix3d& inertia, const char* where) {
  if (!inertia.allFinite()) throw Error("inertia is not finite", where);
  if ((inertia - inertia.transpose()).norm() > 1e-9 * inertia.norm())
    throw Error("inertia is not symmetric", where);
  const Matrix3d sym = 0.5 * (inertia + inertia.transpose());
  Eigen::SelfAdjointEigenSolver<Matrix3d> eig(sym, Eigen::EigenvaluesOnly);
  if (!(eig.eigenvalues().minCoeff() > 0)) throw Error("inertia is not positive definite", where);
  return sym;
}

// --- Motion models --------------------------------------------------------------

struct StepContext {
  double dt;
  double time;  // at the end of the step
  Vector3d gravity;
};

struct DynamicMotion {
  double inv_mass;
  Matrix3d inertia;      // body frame
  Matrix3d inv_inertia;  // body frame
  Vector3d force = Vector3d::Zero();
  Vector3d torque = Vector3d::Zero();
};

struct FixedMotion {};

struct ConstantMotion {
  Pose start;
  ConstantVelocity velocity;
  double start_time;
};

struct TrajectoryMotion {
  Trajectory trajectory;
};

struct VehicleMotion {
  BicycleParams params;
  Quaterniond start_orientation;
  double start_heading;
  double heading;
  double speed = 0, steering = 0;        // input for the next step
  double last_speed = 0, last_rate = 0;  // used in the previous step, for accelerations
  // Until the first step the vehicle has no earlier motion to jump from: the
  // input it is given then is how it moves from its first instant.
  bool started = false;
};

void advance(DynamicMotion& m, BodyState& s, const StepContext& c) {
  const Matrix3d r = s.pose.orientation.toRotationMatrix();
  const Matrix3d inertia_world = r * m.inertia * r.transpose();
  const Matrix3d inv_inertia_world = r * m.inv_inertia * r.transpose();
  const Vector3d& w = s.angular_velocity;
  s.linear_acceleration = m.force * m.inv_mass + c.gravity;
  s.angular_acceleration = inv_inertia_world * (m.torque - w.cross(inertia_world * w));
  // Velocities first, then positions from the new velocities: the symplectic
  // ordering, which keeps energy bounded where explicit Euler would grow it.
  s.linear_velocity += s.linear_acceleration * c.dt;
  s.angular_velocity += s.angular_acceleration * c.dt;
  s.pose.position += s.linear_velocity * c.dt;
  s.pose.orientation = (exp_map(s.angular_velocity * c.dt) * s.pose.orientation).normalized();
  m.force.setZero();
  m.torque.setZero();
}

void advance(FixedMotion&, BodyState&, const StepContext&) {}

BodyState evaluate(const ConstantMotion& m, double time) {
  // Closed form from the start rather than integration, so there is no drift.
  const double tau = time - m.start_time;
  BodyState s;
  s.pose.position = m.start.position + m.velocity.linear * tau;
  s.pose.orientation = (exp_map(m.velocity.angular * tau) * m.start.orientation).normalized();
  s.linear_velocity = m.velocity.linear;
  s.angular_velocity = m.velocity.angular;
  return s;
}

void advance(ConstantMotion& m, BodyState& s, const StepContext& c) { s = evaluate(m, c.time); }

// 2^-13 s: see the Trajectory comment in the header.
constexpr double trajectory_h = 1.0 / 8192.0;

BodyState evaluate(const TrajectoryMotion& m, double t) {
  const char* where = "World trajectory";
  const double h = trajectory_h;
  const Pose before = checked(m.trajectory(t - h), where);
  const Pose now = checked(m.trajectory(t), where);
  const Pose after = checked(m.trajectory(t + h), where);
  BodyState s;
  s.pose = now;
  s.linear_velocity = (after.position - before.position) / (2 * h);
  s.linear_acceleration = (after.position - 2 * now.position + before.position) / (h * h);
  // One-sided rates are the angular velocity at t +- h/2 to O(h^2); their mean
  // and difference give w(t) and dw/dt at t to O(h^2) from the same 3 samples.
  const Vector3d w_after = log_map(after.orientation * now.orientation.conjugate()) / h;
  const Vector3d w_before = log_map(now.orientation * before.orientation.conjugate()) / h;
  s.angular_velocity = 0.5 * (w_after + w_before);
  s.angular_acceleration = (w_after - w_before) / h;
  return s;
}

void advance(TrajectoryMotion& m, BodyState& s, const StepContext& c) { s = evaluate(m, c.time); }

Vector3d heading_direction(double heading) { return {std::cos(heading), std::sin(heading), 0}; }

// sin(x)/x, with the series where the quotient would lose digits.
double sinc(double x) { return std::abs(x) < 1e-4 ? 1 - x * x / 6 : std::sin(x) / x; }

double yaw_rate(const VehicleMotion& m) { return m.speed * std::tan(m.steering) / m.params.wheelbase; }

// The state of a vehicle moving steadily at its current input: velocity
// along the heading, yaw rate, centripetal acceleration only.
void set_steady_motion(const VehicleMotion& m, BodyState& s) {
  s.linear_velocity = m.speed * heading_direction(m.heading);
  s.angular_velocity = Vector3d(0, 0, yaw_rate(m));
  s.linear_acceleration = s.angular_velocity.cross(s.linear_velocity);
  s.angular_acceleration = Vector3d::Zero();
}

void advance(VehicleMotion& m, BodyState& s, const StepContext& c) {
  if (!m.started) {
    m.last_speed = m.speed;
    m.last_rate = yaw_rate(m);
    m.started = true;
  }
  const double rate = yaw_rate(m);
  const double turn = rate * c.dt;
  // Inputs are held over the step, so the path is an exact circular arc (or a
  // line): its chord has length v dt sinc(turn/2) along the mid-step heading.
  // This is exact for any step size and has no 1/rate singularity.
  const double chord = m.speed * c.dt * sinc(0.5 * turn);
  s.pose.position += chord * heading_direction(m.heading + 0.5 * turn);
  m.heading += turn;
  s.pose.orientation = (yaw(m.heading - m.start_heading) * m.start_orientation).normalized();
  const Vector3d dir = heading_direction(m.heading);
  s.linear_velocity = m.speed * dir;
  s.angular_velocity = Vector3d(0, 0, rate);
  // Centripetal from the turn, plus the speed change since the previous step
  // spread over this one (inputs change in jumps; an IMU should see them).
  s.linear_acceleration = s.angular_velocity.cross(s.linear_velocity) + (m.speed - m.last_speed) / c.dt * dir;
  s.angular_acceleration = Vector3d(0, 0, (rate - m.last_rate) / c.dt);
  m.last_speed = m.speed;
  m.last_rate = rate;
}

using Motion = std::variant<DynamicMotion, FixedMotion, ConstantMotion, TrajectoryMotion, VehicleMotion>;

BodyKind kind_of(const Motion& motion) {
  struct Visitor {
    BodyKind operator()(const DynamicMotion&) const { return BodyKind::dynamic; }
    BodyKind operator()(const FixedMotion&) const { return BodyKind::fixed; }
    BodyKind operator()(const ConstantMotion&) const { return BodyKind::constant_velocity; }
    BodyKind operator()(const TrajectoryMotion&) const { return BodyKind::trajectory; }
    BodyKind operator()(const VehicleMotion&) const { return BodyKind::vehicle; }
  };
  return std::visit(Visitor{}, motion);
}

}  // namespace

// --- Free functions ---------------------------------------------------------------

void check_pose(const Pose& p, const std::string& where) {
  require_finite(p.position, "position", where);
  const double n = p.orientation.norm();
  if (!p.orientation.coeffs().allFinite() || !(n > 1e-12))
    throw Error("orientation is not a finite non-zero quaternion", where);
}

void check_state(const BodyState& s, const std::string& where) {
  check_pose(s.pose, where);
  require_finite(s.linear_velocity, "linear velocity", where);
  require_finite(s.angular_velocity, "angular velocity", where);
  require_finite(s.linear_acceleration, "linear acceleration", where);
  require_finite(s.angular_acceleration, "angular acceleration", where);
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  s = checked_s(s);
  Pose p;
  p.position = (1 - s) * a.position + s * b.position;
  p.orientation = a.orientation.slerp(s, b.orientation).normalized();  // Eigen's slerp takes the short arc
  return p;
}

Pose compose(const Pose& parent, const Pose& local) {
  Pose p;
  p.position = parent.position + parent.orientation * local.position;
  p.orientation = (parent.orientation * local.orientation).normalized();
  return p;
}

BodyState interpolate(const BodyState& a, const BodyState& b, double s) {
  s = checked_s(s);
  BodyState r;
  r.pose = interpolate(a.pose, b.pose, s);
  r.linear_velocity = (1 - s) * a.linear_velocity + s * b.linear_velocity;
  r.angular_velocity = (1 - s) * a.angular_velocity + s * b.angular_velocity;
  r.linear_acceleration = (1 - s) * a.linear_acceleration + s * b.linear_acceleration;
  r.angular_acceleration = (1 - s) * a.angular_acceleration + s * b.angular_acceleration;
  return r;
}

// --- World --------------------------------------------------------------------------

namespace detail {
struct WorldBody {
  BodyState state;
  Motion motion;
};
}  // namespace detail

using detail::WorldBody;

World::World(Vector3d gravity) : gravity_(gravity) { require_finite(gravity_, "gravity", "World"); }
World::~World() = default;
World::World(const World&) = default;
World::World(World&&) noexcept = default;
World& World::operator=(const World&) = default;
World& World::operator=(World&&) noexcept = default;

WorldBody& World::body(BodyId id, const char* where) {
  return const_cast<WorldBody&>(std::as_const(*this).body(id, where));
}

const WorldBody& World::body(BodyId id, const char* where) const {
  if (id >= bodies_.size()) throw Error("unknown body id " + std::to_string(id), where);
  return bodies_[id];
}

BodyId World::add(WorldBody&& b) {
  bodies_.push_back(std::move(b));
  return static_cast<BodyId>(bodies_.size() - 1);
}

BodyId World::add_body(const RigidBodyParams& p) {
  const char* where = "World::add_body";
  if (!(p.mass > 0) || !std::isfinite(p.mass)) throw Error("mass must be positive and finite", where);
  const Matrix3d inertia = checked_inertia(p.inertia, where);
  BodyState s = checked(p.initial, where);
  if (p.fixed) {
    // A fixed body carries its pose only: anything else would have an IMU on
    // it report motion that never happens.
    BodyState rest;
    rest.pose = s.pose;
    return add({rest, FixedMotion{}});
  }
  return add({s, DynamicMotion{1 / p.mass, inertia, inertia.inverse()}});
}

BodyId World::add_kinematic(const Pose& start, const ConstantVelocity& v) {
  const char* where = "World::add_kinematic";
  require_finite(v.linear, "linear velocity", where);
  require_finite(v.angular, "angular velocity", where);
  ConstantMotion m{checked(start, where), v, time_};
  return add({evaluate(m, time_), m});
}

BodyId World::add_kinematic(const Trajectory& trajectory) {
  if (!trajectory) throw Error("empty trajectory", "World::add_kinematic");
  TrajectoryMotion m{trajectory};
  return add({evaluate(m, time_), m});
}

BodyId World::add_vehicle(const Pose& start, const BicycleParams& p) {
  const char* where = "World::add_vehicle";
  if (!(p.wheelbase > 0) || !std::isfinite(p.wheelbase)) throw Error("wheelbase must be positive", where);
  if (!(p.max_steer > 0 && p.max_steer < std::numbers::pi / 2)) throw Error("max_steer must be in (0, pi/2)", where);
  BodyState s;
  s.pose = checked(start, where);
  const Vector3d forward = s.pose.orientation * Vector3d::UnitX();
  if (std::hypot(forward.x(), forward.y()) < 1e-6)
    throw Error("vehicle body +x is vertical, so it has no heading", where);
  const double heading = std::atan2(forward.y(), forward.x());
  return add({s, VehicleMotion{p, s.pose.orientation, heading, heading}});
}

void World::set_vehicle_input(BodyId id, double speed, double steering) {
  const char* where = "World::set_vehicle_input";
  auto* v = std::get_if<VehicleMotion>(&body(id, where).motion);
  if (!v) throw Error("body " + std::to_string(id) + " is not a vehicle", where);
  if (!std::isfinite(speed) || !std::isfinite(steering)) throw Error("input is not finite", where);
  v->speed = speed;
  v->steering = std::clamp(steering, -v->params.max_steer, v->params.max_steer);
  if (!v->started) set_steady_motion(*v, body(id, where).state);
}

// Forces go to dynamic bodies; fixed bodies absorb them (like infinite mass),
// and prescribed motion rejects them, since silently ignoring would hide a bug.
static DynamicMotion* force_target(WorldBody& b, BodyId id, const char* where) {
  if (auto* d = std::get_if<DynamicMotion>(&b.motion)) return d;
  if (std::holds_alternative<FixedMotion>(b.motion)) return nullptr;
  throw Error("body " + std::to_string(id) + " has prescribed motion; forces cannot move it", where);
}

void World::apply_force(BodyId id, const Vector3d& force, const Vector3d& point) {
  const char* where = "World::apply_force";
  WorldBody& b = body(id, where);
  require_finite(force, "force", where);
  require_finite(point, "point", where);
  if (DynamicMotion* d = force_target(b, id, where)) {
    d->force += force;
    d->torque += (point - b.state.pose.position).cross(force);  // about the COM = body origin
  }
}

void World::apply_torque(BodyId id, const Vector3d& torque) {
  const char* where = "World::apply_torque";
  WorldBody& b = body(id, where);
  require_finite(torque, "torque", where);
  if (DynamicMotion* d = force_target(b, id, where)) d->torque += torque;
}

void World::step(double dt) {
  if (!(dt > 0) || !std::isfinite(dt)) throw Error("time step must be positive and finite", "World::step");
  const StepContext c{dt, time_ + dt, gravity_};
  for (WorldBody& b : bodies_) std::visit([&](auto& m) { advance(m, b.state, c); }, b.motion);
  time_ = c.time;
}

BodyKind World::kind(BodyId id) const { return kind_of(body(id, "World::kind").motion); }
size_t World::body_count() const { return bodies_.size(); }
bool World::has_body(BodyId id) const { return id < bodies_.size(); }
BodyState World::state(BodyId id) const { return body(id, "World::state").state; }

// --- ExternalWorld ----------------------------------------------------------------

ExternalWorld::ExternalWorld(Vector3d gravity) : gravity_(gravity) {
  require_finite(gravity_, "gravity", "ExternalWorld");
}

BodyId ExternalWorld::add_body(const BodyState& initial) {
  states_.push_back(checked(initial, "ExternalWorld::add_body"));
  return static_cast<BodyId>(states_.size() - 1);
}

void ExternalWorld::set_state(BodyId id, const BodyState& s) {
  const char* where = "ExternalWorld::set_state";
  if (!has_body(id)) throw Error("unknown body id " + std::to_string(id), where);
  states_[id] = checked(s, where);
}

void ExternalWorld::set_time(double t) {
  const char* where = "ExternalWorld::set_time";
  if (!std::isfinite(t)) throw Error("time is not finite", where);
  if (t < time_) throw Error("time went backwards from " + std::to_string(time_) + " to " + std::to_string(t), where);
  time_ = t;
}

void ExternalWorld::set_gravity(const Vector3d& g) {
  require_finite(g, "gravity", "ExternalWorld::set_gravity");
  gravity_ = g;
}

BodyState ExternalWorld::state(BodyId id) const {
  if (!has_body(id)) throw Error("unknown body id " + std::to_string(id), "ExternalWorld::state");
  return states_[id];
}

}  // namespace sensorcl
