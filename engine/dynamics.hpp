#pragma once
// Dynamics layer: where the bodies that carry sensors are, and how they move.
//
// The sensor manager only ever reads a WorldView, so SensorCL can be driven by
// its own World (rigid bodies, scripted motion, a kinematic car) or by any
// outside physics engine or log through ExternalWorld.
//
// Conventions (all double precision, SI units):
//   * Pose (engine/base/pose.hpp) is body-to-world: p_world = orientation * p_body + position.
//   * Velocities and accelerations are world-frame and refer to the body
//     origin, which for dynamic bodies is the centre of mass.
//   * linear_acceleration is kinematic, d^2 position / dt^2. It is NOT a
//     specific force: a body in free fall stores a = gravity, a body at rest
//     stores 0. An IMU obtains its specific force as a - gravity().
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/base/pose.hpp"

namespace sensorcl {

using BodyId = uint32_t;


struct SENSORCL_API BodyState {
  Pose pose;
  Eigen::Vector3d linear_velocity = Eigen::Vector3d::Zero();       // world, body origin, m/s
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();      // world, rad/s
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();   // world, m/s^2, kinematic (see top)
  Eigen::Vector3d angular_acceleration = Eigen::Vector3d::Zero();  // world, rad/s^2
};

// Pose as above; velocities and accelerations lerped. Same clamping of s.
SENSORCL_API BodyState interpolate(const BodyState& a, const BodyState& b, double s);
// check_pose, and every velocity and acceleration finite.
SENSORCL_API void check_state(const BodyState&, const std::string& where);

// What the sensor manager reads each step. World implements it; users driving
// SensorCL from their own physics (Project Chrono, Bullet, a recorded log)
// implement it or use ExternalWorld.
class SENSORCL_API WorldView {
public:
  virtual ~WorldView() = default;
  virtual double time() const = 0;
  virtual size_t body_count() const = 0;
  virtual bool has_body(BodyId) const = 0;
  virtual BodyState state(BodyId) const = 0;    // throws sensorcl::Error for unknown ids
  virtual Eigen::Vector3d gravity() const = 0;  // world frame
};

struct SENSORCL_API RigidBodyParams {
  double mass = 1;                                               // kg, > 0
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();         // body frame about COM, SPD
  BodyState initial;                                             // its accelerations are replaced at the first step
  bool fixed = false;  // never moves; velocities and accelerations forced to zero
};

// Prescribed motion for kinematic bodies, world frame.
struct SENSORCL_API ConstantVelocity {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();
};

// pose = trajectory(t) at every time. Velocities and accelerations come from
// central differences with h = 2^-13 s (about 1.2e-4 s): a power of two keeps
// t +- h exact for |t| < 2^39 s, and the value balances truncation error
// (~h^2 * derivative) against rounding (~1e-16 * |position| / h^2, so about
// 1e-5 m/s^2 at 1 km from the origin). The function is therefore also called
// at t - h and t + h and must be defined there (also before time 0).
using Trajectory = std::function<Pose(double t)>;

// Kinematic bicycle, reference point at the rear axle: inputs speed (m/s,
// along the heading, negative = reverse) and steering angle (rad, + = left).
// The body moves on the x-y plane keeping its z, roll and pitch; it yaws
// about world z at v / wheelbase * tan(steer). The heading is body +x
// projected onto the x-y plane (so body +x itself for a level start pose).
struct SENSORCL_API BicycleParams {
  double wheelbase = 2.7;  // m, > 0
  double max_steer = 0.6;  // rad, in (0, pi/2)
};

enum class BodyKind { dynamic, fixed, constant_velocity, trajectory, vehicle };

namespace detail {
struct WorldBody;  // World's per-body record, defined in dynamics.cpp
}

class SENSORCL_API World : public WorldView {
public:
  explicit World(Eigen::Vector3d gravity = {0, 0, -9.81});
  ~World() override;
  World(const World&);
  World(World&&) noexcept;
  World& operator=(const World&);
  World& operator=(World&&) noexcept;

  // Ids are dense, 0, 1, 2, ... in order of addition, and never reused.
  BodyId add_body(const RigidBodyParams&);  // dynamic (or fixed)
  // start is the pose at the current time(); it then moves at `velocity`.
  BodyId add_kinematic(const Pose& start, const ConstantVelocity& velocity);
  BodyId add_kinematic(const Trajectory&);
  BodyId add_vehicle(const Pose& start, const BicycleParams&);

  // Takes effect from the next step. Steering is clamped to +-max_steer
  // (with a warning, once per vehicle).
  // Error if the body is not a vehicle or an input is not finite.
  // Before the vehicle's first step the input is its initial motion: the
  // state reports that velocity at once, and the first step no jump. Later
  // changes are jumps, seen as (change) / dt over the next step.
  void set_vehicle_input(BodyId, double speed, double steering);

  // Accumulate until the next step, then are cleared. A force at a point adds
  // the torque (point - COM) x force. No effect on fixed bodies; Error on
  // kinematic bodies and vehicles, whose motion is prescribed.
  void apply_force(BodyId, const Eigen::Vector3d& force_world, const Eigen::Vector3d& point_world);
  void apply_torque(BodyId, const Eigen::Vector3d& torque_world);

  // Advances every body by dt (> 0 and finite, Error otherwise).
  // Dynamic bodies: semi-implicit (symplectic) Euler. v += a dt, x += v dt
  // with a = F/m + g; w += alpha dt with alpha = I_w^-1 (tau - w x I_w w),
  // I_w = R I R^T; orientation q = exp(w dt) q (exact exponential map of the
  // new w), renormalised. The stored accelerations are the a and alpha used.
  // Kinematic bodies are evaluated in closed form at the new time; vehicles
  // follow the exact arc for inputs held over the step, and their stored
  // accelerations are centripetal plus (input change) / dt.
  void step(double dt);

  BodyKind kind(BodyId) const;

  double time() const override { return time_; }
  size_t body_count() const override;
  bool has_body(BodyId) const override;
  BodyState state(BodyId) const override;
  Eigen::Vector3d gravity() const override { return gravity_; }

private:
  detail::WorldBody& body(BodyId, const char* where);
  const detail::WorldBody& body(BodyId, const char* where) const;
  BodyId add(detail::WorldBody&&);

  Eigen::Vector3d gravity_;
  double time_ = 0;
  std::vector<detail::WorldBody> bodies_;
};

// For users who step their own physics: they hand in body states each step.
// States are stored as given (orientation renormalised); nothing is integrated.
class SENSORCL_API ExternalWorld : public WorldView {
public:
  explicit ExternalWorld(Eigen::Vector3d gravity = {0, 0, -9.81});

  BodyId add_body(const BodyState& initial);  // ids dense from 0
  void set_state(BodyId, const BodyState&);   // Error for unknown ids or non-finite values
  void set_time(double t);                    // must be finite and not go backwards (Error)
  void set_gravity(const Eigen::Vector3d&);   // must be finite (Error)

  double time() const override { return time_; }
  size_t body_count() const override { return states_.size(); }
  bool has_body(BodyId id) const override { return id < states_.size(); }
  BodyState state(BodyId) const override;
  Eigen::Vector3d gravity() const override { return gravity_; }

private:
  Eigen::Vector3d gravity_;
  double time_ = 0;
  std::vector<BodyState> states_;
};

}  // namespace sensorcl
