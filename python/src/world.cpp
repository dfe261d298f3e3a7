// Worlds for Python: SensorCL's own (bodies, scripted motion, a kinematic
// car) and ExternalWorld, whose body states Python sets every step (a
// physics engine of one's own, a log). Vectors are 3-element arrays, world
// frame, SI units (engine/dynamics.hpp).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include "python/src/bindings.hpp"
#include "sensorcl/engine/dynamics.hpp"

namespace sensorcl::python {

namespace {

constexpr Vec3 kZero{0, 0, 0};
constexpr Vec3 kGravity{0, 0, -9.81};

BodyState make_state(const Pose& pose, const Vec3& linear_velocity, const Vec3& angular_velocity,
                     const Vec3& linear_acceleration, const Vec3& angular_acceleration) {
  BodyState s;
  s.pose = pose;
  s.linear_velocity = vec(linear_velocity);
  s.angular_velocity = vec(angular_velocity);
  s.linear_acceleration = vec(linear_acceleration);
  s.angular_acceleration = vec(angular_acceleration);
  return s;
}

// A read-write vector property of BodyState.
template <Eigen::Vector3d BodyState::*member>
auto vector_property() {
  return std::make_pair([](const BodyState& s) { return s.*member; },
                        [](BodyState& s, const Vec3& v) { s.*member = vec(v); });
}

// The keyword arguments of a body state, all but the pose defaulting to zero.
#define SENSORCL_STATE_ARGS                                                                          \
  nb::arg("pose"), nb::arg("linear_velocity") = kZero, nb::arg("angular_velocity") = kZero, \
      nb::arg("linear_acceleration") = kZero, nb::arg("angular_acceleration") = kZero

}  // namespace

void bind_world(nb::module_& m) {
  nb::class_<BodyState>(m, "BodyState", "A body's pose, velocities and accelerations (world frame, body origin).")
      .def("__init__",
           [](BodyState* self, const Pose& pose, const Vec3& v, const Vec3& w, const Vec3& a, const Vec3& alpha) {
             new (self) BodyState(make_state(pose, v, w, a, alpha));
           },
           SENSORCL_STATE_ARGS)
      .def_rw("pose", &BodyState::pose)
      .def_prop_rw("linear_velocity", vector_property<&BodyState::linear_velocity>().first,
                   vector_property<&BodyState::linear_velocity>().second)
      .def_prop_rw("angular_velocity", vector_property<&BodyState::angular_velocity>().first,
                   vector_property<&BodyState::angular_velocity>().second)
      .def_prop_rw("linear_acceleration", vector_property<&BodyState::linear_acceleration>().first,
                   vector_property<&BodyState::linear_acceleration>().second)
      .def_prop_rw("angular_acceleration", vector_property<&BodyState::angular_acceleration>().first,
                   vector_property<&BodyState::angular_acceleration>().second);

  nb::class_<WorldView>(m, "WorldView", "What a SensorManager reads: World or ExternalWorld.")
      .def_prop_ro("time", &WorldView::time)
      .def_prop_ro("body_count", &WorldView::body_count)
      .def("state", &WorldView::state, nb::arg("body"))
      .def_prop_ro("gravity", &WorldView::gravity);

  nb::class_<World, WorldView>(m, "World", "SensorCL's own dynamics: rigid bodies, scripted motion, vehicles.")
      .def(
          "__init__", [](World* self, const Vec3& g) { new (self) World(vec(g)); }, nb::arg("gravity") = kGravity)
      .def(
          "add_fixed",
          [](World& w, const Pose& pose) {
            RigidBodyParams p;
            p.initial.pose = pose;
            p.fixed = true;
            return w.add_body(p);
          },
          nb::arg("pose") = Pose{}, "A body that never moves; returns its id.")
      .def(
          "add_body",
          [](World& w, const Pose& pose, double mass, const Eigen::Matrix3d& inertia, const Vec3& v, const Vec3& omega) {
            RigidBodyParams p;
            p.mass = mass;
            p.inertia = inertia;
            p.initial.pose = pose;
            p.initial.linear_velocity = vec(v);
            p.initial.angular_velocity = vec(omega);
            return w.add_body(p);
          },
          nb::arg("pose") = Pose{}, nb::arg("mass") = 1.0, nb::arg("inertia") = Eigen::Matrix3d::Identity(),
          nb::arg("linear_velocity") = kZero, nb::arg("angular_velocity") = kZero,
          "A dynamic rigid body (gravity, forces); returns its id.")
      .def(
          "add_kinematic",
          [](World& w, const Pose& start, const Vec3& linear, const Vec3& angular) {
            return w.add_kinematic(start, ConstantVelocity{vec(linear), vec(angular)});
          },
          nb::arg("start"), nb::arg("linear_velocity") = kZero, nb::arg("angular_velocity") = kZero,
          "A body moving at constant velocity from start; returns its id.")
      .def(
          "add_trajectory",
          [](World& w, nb::callable trajectory) {
            PyCallable call(std::move(trajectory));
            return w.add_kinematic(Trajectory([call](double t) { return call.call_as<Pose>(t); }));
          },
          nb::arg("trajectory"),
          "A body whose pose is trajectory(t) (a Pose or 4x4 matrix), also called just before and after each "
          "step's time for velocities; returns its id.")
      .def(
          "add_vehicle",
          [](World& w, const Pose& start, double wheelbase, double max_steer) {
            return w.add_vehicle(start, BicycleParams{wheelbase, max_steer});
          },
          nb::arg("start"), nb::arg("wheelbase") = 2.7, nb::arg("max_steer") = 0.6,
          "A kinematic bicycle (reference point at the rear axle); returns its id.")
      .def("set_vehicle_input", &World::set_vehicle_input, nb::arg("vehicle"), nb::arg("speed"), nb::arg("steering"),
           "Speed (m/s) and steering angle (rad, + left), from the next step.")
      .def(
          "apply_force", [](World& w, BodyId b, const Vec3& f, const Vec3& p) { w.apply_force(b, vec(f), vec(p)); },
          nb::arg("body"), nb::arg("force"), nb::arg("point"), "World-frame force (N) at a world point, until the next step.")
      .def(
          "apply_torque", [](World& w, BodyId b, const Vec3& t) { w.apply_torque(b, vec(t)); }, nb::arg("body"),
          nb::arg("torque"))
      .def("step", &World::step, nb::arg("dt"), "Advances every body by dt seconds.");

  nb::class_<ExternalWorld, WorldView>(m, "ExternalWorld",
                                       "Body states handed in from outside each step; nothing is integrated.")
      .def(
          "__init__", [](ExternalWorld* self, const Vec3& g) { new (self) ExternalWorld(vec(g)); },
          nb::arg("gravity") = kGravity)
      .def(
          "add_body",
          [](ExternalWorld& w, const Pose& pose, const Vec3& v, const Vec3& omega, const Vec3& a, const Vec3& alpha) {
            return w.add_body(make_state(pose, v, omega, a, alpha));
          },
          SENSORCL_STATE_ARGS, "Returns the body's id (dense from 0).")
      .def(
          "set_state",
          [](ExternalWorld& w, BodyId id, const Pose& pose, const Vec3& v, const Vec3& omega, const Vec3& a,
             const Vec3& alpha) { w.set_state(id, make_state(pose, v, omega, a, alpha)); },
          nb::arg("body"), SENSORCL_STATE_ARGS)
      .def("set_time", &ExternalWorld::set_time, nb::arg("t"), "Simulated seconds; never backwards.")
      .def(
          "set_gravity", [](ExternalWorld& w, const Vec3& g) { w.set_gravity(vec(g)); }, nb::arg("gravity"));
}

}  // namespace sensorcl::python
