#pragma once
// Imu: a 3-axis accelerometer and a 3-axis gyroscope at one mount point, a
// lockstep sensor (report section 6).
//
// Frames (sensor frame = body orientation * mount orientation; SI units;
// channels of 1 x 1 element of 3 float32 components, unit as Channel::unit):
//   "accel"       specific force, "m/s^2" (at rest on a level table
//                 with gravity (0, 0, -9.81): (0, 0, +9.81))
//   "gyro"        angular velocity, "rad/s"
//   "accel_true", "gyro_true": the same without any error model (window
//                           averaged ground truth)
//
// Ground truth at every dynamics step, for a mount point at r = R_body *
// mount.position from the body origin (world frame):
//   a_mount = a + alpha x r + omega x (omega x r)   (rigid-body kinematics)
//   f_world = a_mount - g                           (specific force)
//   accel   = R_sensor^T f_world,  gyro = R_sensor^T omega,
//   R_sensor = R_body * R_mount (sensor-to-world).
// The specific force is formed in one frame (world) and only then rotated
// into the sensor frame, lever arm included - not world acceleration added
// to body-frame gravity (the Chrono::Sensor mistake).
//
// Both are averaged over the collection window (TruthHistory's rule,
// sensors/noise_models.hpp), then the error model of each channel is applied:
//   out = (1 + scale_error) * truth + bias(t) + white noise, clamped to +-range
// with bias(t) = constant + random walk (eq. 6.1 / 6.2) + Gauss-Markov,
// advanced every dynamics step and averaged over the window like the truth.
// See noise_models.hpp for the mapping of the parameters to the report's
// r_a, b_0, t_a. Philox elements: accelerometer 0, gyroscope 1.
#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/sensors/noise_models.hpp"

namespace sensorcl {

struct SENSORCL_API ImuParams {
  AxisParams accel;  // m/s^2
  AxisParams gyro;   // rad/s
};

class SENSORCL_API Imu : public LockstepSensor {
public:
  // Throws sensorcl::Error for bad timing or parameters.
  Imu(std::string name, Mount mount, SensorTiming timing, ImuParams params = {});
  void validate() const override;
  const ImuParams& params() const { return params_; }

  void on_step(double t, const BodyState& body, const WorldView& world) override;
  Frame make_frame(uint64_t k, const FilterContext& ctx) override;

private:
  ImuParams params_;
  TruthHistory<2> history_;
  BiasProcess bias_[2];
};

// Specific force and angular velocity in the sensor frame of a sensor mounted
// at `mount` (sensor-to-body) on a body in state `body`, gravity `g` (world).
// Columns: 0 specific force (m/s^2), 1 angular velocity (rad/s).
SENSORCL_API Eigen::Matrix<double, 3, 2> imu_truth(const BodyState& body, const Pose& mount, const Eigen::Vector3d& g);

}  // namespace sensorcl
