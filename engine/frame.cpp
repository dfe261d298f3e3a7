// Frame look-ups and poses (engine/frame.hpp).
#include "sensorcl/engine/frame.hpp"

#include <cmath>

namespace sensorcl {

const Channel* Frame::find(std::string_view name) const {
  for (const auto& c : channels)
    if (c.name == name) return &c;
  return nullptr;
}

Channel* Frame::find(std::string_view name) {
  for (auto& c : channels)
    if (c.name == name) return &c;
  return nullptr;
}

const Channel& Frame::channel(std::string_view name) const {
  if (const Channel* c = find(name)) return *c;
  throw Error("no channel '" + std::string(name) + "'",
              "frame " + std::to_string(sequence) + " of sensor '" + sensor_name + "'");
}

Channel& Frame::channel(std::string_view name) {
  return const_cast<Channel&>(static_cast<const Frame&>(*this).channel(name));
}

Pose Frame::pose_at(double f) const {
  f = std::clamp(f, 0.0, 1.0);
  Eigen::Vector4d q0 = pose_start.orientation.coeffs(), q1 = pose_end.orientation.coeffs();
  if (q0.dot(q1) < 0) q1 = -q1;  // the short way, as pose_window() packs it
  Pose p;
  p.position = pose_start.position + f * (pose_end.position - pose_start.position);
  p.orientation.coeffs() = (q0 + f * (q1 - q0)).normalized();
  return p;
}

}  // namespace sensorcl
