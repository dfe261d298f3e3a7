#include "sensorcl/sensors/imu.hpp"

namespace sensorcl {

Eigen::Matrix<double, 3, 2> imu_truth(const BodyState& body, const Pose& mount, const Eigen::Vector3d& g) {
  const Eigen::Matrix3d r_body = body.pose.orientation.toRotationMatrix();
  const Eigen::Vector3d r = r_body * mount.position;  // lever arm, world frame
  const Eigen::Vector3d& w = body.angular_velocity;
  const Eigen::Vector3d a_mount = body.linear_acceleration + body.angular_acceleration.cross(r) + w.cross(w.cross(r));
  const Eigen::Matrix3d world_to_sensor = (r_body * mount.orientation.toRotationMatrix()).transpose();
  Eigen::Matrix<double, 3, 2> m;
  m.col(0) = world_to_sensor * (a_mount - g);
  m.col(1) = world_to_sensor * w;
  return m;
}

Imu::Imu(std::string name, Mount mount, SensorTiming timing, ImuParams params)
    : LockstepSensor(std::move(name), mount, timing), params_(params) {
  Imu::validate();
  bias_[0] = BiasProcess(params_.accel.noise, 0);
  bias_[1] = BiasProcess(params_.gyro.noise, 1);
}

void Imu::validate() const {
  Sensor::validate();
  params_.accel.validate("IMU '" + name() + "' accelerometer");
  params_.gyro.validate("IMU '" + name() + "' gyroscope");
}

void Imu::on_step(double t, const BodyState& body, const WorldView& world) {
  history_.add(t, imu_truth(body, mount().pose, world.gravity()));
}

Frame Imu::make_frame(uint64_t k, const FilterContext& ctx) {
  using Part = TruthHistory<2>::Part;
  history_.process(bias_, ctx.stream);
  const auto truth = history_.average(ctx.start, ctx.end, Part::truth);
  const auto bias = history_.average(ctx.start, ctx.end, Part::bias);
  Frame f;
  f.channels.reserve(4);
  f.channels.push_back(vector_channel(
      "accel", apply_axis_model(params_.accel, truth.col(0), bias.col(0), ctx.stream, k, 0), "m/s^2"));
  f.channels.push_back(vector_channel(
      "gyro", apply_axis_model(params_.gyro, truth.col(1), bias.col(1), ctx.stream, k, 1), "rad/s"));
  f.channels.push_back(vector_channel("accel_true", truth.col(0), "m/s^2"));
  f.channels.push_back(vector_channel("gyro_true", truth.col(1), "rad/s"));
  history_.drop_before(frame_start(k + 1));
  return f;
}

}  // namespace sensorcl
