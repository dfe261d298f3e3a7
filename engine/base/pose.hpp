#pragma once
// A rigid pose in double precision, and the operations every layer needs.
// Pose maps a frame's coordinates into its parent's (body-to-world,
// sensor-to-body, sensor-to-world): p_parent = orientation * p + position.
// Conventions of all frames: docs/conventions.md.
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

struct SENSORCL_API Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // body-to-world
};

// Linear in position, slerp (shortest arc) in orientation. s is clamped to
// [0, 1] so that a ratio like (t - t0) / (t1 - t0) that rounds just outside
// still works; NaN throws sensorcl::Error.
SENSORCL_API Pose interpolate(const Pose& a, const Pose& b, double s);
// parent * local: the pose of `local` (given in parent's frame) in the world.
SENSORCL_API Pose compose(const Pose& parent, const Pose& local);
// Error (at `where`) unless the position is finite and the orientation a
// finite, non-zero quaternion (any length: users' quaternions drift off unit).
SENSORCL_API void check_pose(const Pose&, const std::string& where);

// Error "<what> is not finite" at `where` unless every component is finite.
SENSORCL_API void check_finite(const Eigen::Vector3d& v, const char* what, const std::string& where);
// s clamped to [0, 1]; Error for NaN. The interpolation parameter of every
// interpolate() (a ratio like (t - t0) / (t1 - t0) may round just outside).
SENSORCL_API double interpolation_fraction(double s);

}  // namespace sensorcl
