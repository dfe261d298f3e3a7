#include "sensorcl/scene/pose_window.hpp"

namespace sensorcl {
namespace {

void write_position_rotation(const Pose& pose, float* position, float* rotation) {
  for (int k = 0; k < 3; ++k) position[k] = static_cast<float>(pose.position[k]);
  position[3] = 0.0f;
  const Eigen::Quaterniond q = pose.orientation.normalized();
  rotation[0] = float(q.x()), rotation[1] = float(q.y()), rotation[2] = float(q.z()), rotation[3] = float(q.w());
}

}  // namespace

PoseWindow pose_window(const Pose& start, const Pose& end) {
  PoseWindow w{};
  write_position_rotation(start, w.position_start, w.rotation_start);
  Pose near_end = end;
  if (end.orientation.coeffs().dot(start.orientation.coeffs()) < 0) near_end.orientation.coeffs() *= -1.0;
  write_position_rotation(near_end, w.position_end, w.rotation_end);
  return w;
}

void write_pose_matrix(const Pose& pose, float* m) {
  const Eigen::Matrix3d r = pose.orientation.toRotationMatrix();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[i * 4 + j] = static_cast<float>(r(i, j));
    m[i * 4 + 3] = static_cast<float>(pose.position[i]);
  }
}

}  // namespace sensorcl
