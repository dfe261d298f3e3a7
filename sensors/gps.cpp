#include "sensorcl/sensors/gps.hpp"

#include <GeographicLib/LocalCartesian.hpp>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

Channel split_double_channel(const char* name, double value) {
  const float hi = static_cast<float>(value);
  const float lo = static_cast<float>(value - static_cast<double>(hi));
  return Channel{name, 1, 1, 2, {hi, lo}};
}

double gps_value(const Frame& frame, const char* name) {
  const Channel* c = frame.find(name);
  if (!c || c->values.size() != 2) throw Error("no two-float channel '" + std::string(name) + "'", "gps_value");
  return static_cast<double>(c->values[0]) + static_cast<double>(c->values[1]);
}

Gps::Gps(std::string name, Mount mount, SensorTiming timing, GpsParams params)
    : LockstepSensor(std::move(name), mount, timing), params_(params) {
  Gps::validate();
  local_ = std::make_unique<GeographicLib::LocalCartesian>(params_.latitude, params_.longitude, params_.altitude);
  bias_[0] = BiasProcess(params_.noise, 0);
}

Gps::~Gps() = default;

void Gps::validate() const {
  Sensor::validate();
  const std::string where = "GPS '" + name() + "'";
  const GpsParams& p = params_;
  if (!(p.latitude >= -90 && p.latitude <= 90))
    throw Error("reference latitude must be in [-90, 90] deg, got " + std::to_string(p.latitude), where);
  if (!(p.longitude >= -180 && p.longitude <= 180))
    throw Error("reference longitude must be in [-180, 180] deg, got " + std::to_string(p.longitude), where);
  if (!std::isfinite(p.altitude)) throw Error("reference altitude must be finite", where);
  const Eigen::Matrix3d& m = p.enu_from_world;
  if (!m.allFinite() || !(m * m.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-9) || !(m.determinant() > 0))
    throw Error("enu_from_world must be a rotation matrix", where);
  p.noise.validate(where + " noise");
}

void Gps::on_step(double t, const BodyState& body, const WorldView&) {
  history_.add(t, params_.enu_from_world * (body.pose.orientation * mount().pose.position + body.pose.position));
}

Eigen::Vector3d Gps::to_geodetic(const Eigen::Vector3d& enu) const {
  Eigen::Vector3d g;
  local_->Reverse(enu.x(), enu.y(), enu.z(), g.x(), g.y(), g.z());
  return g;
}

Eigen::Vector3d Gps::to_enu(const Eigen::Vector3d& geodetic) const {
  Eigen::Vector3d e;
  local_->Forward(geodetic.x(), geodetic.y(), geodetic.z(), e.x(), e.y(), e.z());
  return e;
}

Frame Gps::make_frame(uint64_t k, const FilterContext& ctx) {
  using Part = TruthHistory<1>::Part;
  history_.process(bias_, ctx.stream);
  const Eigen::Vector3d truth = history_.average(ctx.start, ctx.end, Part::truth);
  const Eigen::Vector3d bias = history_.average(ctx.start, ctx.end, Part::bias);
  const Eigen::Vector3d enu = truth + bias + white_noise(params_.noise, ctx.stream, k, 0);
  const Eigen::Vector3d geo = to_geodetic(enu);
  Frame f;
  f.channels.reserve(6);
  f.channels.push_back(split_double_channel("latitude", geo.x()));
  f.channels.push_back(split_double_channel("longitude", geo.y()));
  f.channels.push_back(split_double_channel("altitude", geo.z()));
  f.channels.push_back(split_double_channel("time", 0.5 * (ctx.start + ctx.end)));
  f.channels.push_back(vector_channel("enu", enu));
  f.channels.push_back(vector_channel("enu_true", truth));
  history_.drop_before(frame_start(k + 1));
  return f;
}

}  // namespace sensorcl
