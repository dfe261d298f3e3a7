// Poses: engine/base/pose.hpp.
#include "sensorcl/engine/base/pose.hpp"

#include <algorithm>
#include <cmath>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

void check_finite(const Eigen::Vector3d& v, const char* what, const std::string& where) {
  if (!v.allFinite()) throw Error(std::string(what) + " is not finite", where);
}

double interpolation_fraction(double s) {
  if (std::isnan(s)) throw Error("interpolation parameter is NaN", "interpolate");
  return std::clamp(s, 0.0, 1.0);
}

void check_pose(const Pose& p, const std::string& where) {
  check_finite(p.position, "position", where);
  const double n = p.orientation.norm();
  if (!p.orientation.coeffs().allFinite() || !(n > 1e-12))
    throw Error("orientation is not a finite non-zero quaternion", where);
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  s = interpolation_fraction(s);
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

}  // namespace sensorcl
