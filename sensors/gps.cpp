#include "sensorcl/sensors/gps.hpp"

#include <GeographicLib/LocalCartesian.hpp>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

namespace {

Channel scalar_channel(const char* name, double value, const char* unit) {
  return Channel(name, 1, 1, 1, std::vector<double>{value}, unit);
}

}  // namespace

double gps_value(const Frame& frame, const char* name) {
  const Channel& c = frame.channel(name);
  if (c.size() != 1) throw Error("channel '" + std::string(name) + "' is not one value", "gps_value");
  return c.values<double>()[0];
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
  f.channels.push_back(scalar_channel("latitude", geo.x(), "deg"));
  f.channels.push_back(scalar_channel("longitude", geo.y(), "deg"));
  f.channels.push_back(scalar_channel("altitude", geo.z(), "m"));
  f.channels.push_back(scalar_channel("time", 0.5 * (ctx.start + ctx.end), "s"));
  f.channels.push_back(vector_channel("enu", enu, "m"));
  f.channels.push_back(vector_channel("enu_true", truth, "m"));
  history_.drop_before(frame_start(k + 1));
  return f;
}

}  // namespace sensorcl
