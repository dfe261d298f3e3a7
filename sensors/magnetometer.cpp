#include "sensorcl/sensors/magnetometer.hpp"

#include <memory>

#include <GeographicLib/MagneticModel.hpp>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

bool magnetic_model_available(const std::string& name) {
  try {
    GeographicLib::MagneticModel model(name);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

Eigen::Vector3d magnetic_model_field_ned(const std::string& name, double latitude, double longitude,
                                         double altitude, double year) {
  const std::string where = "magnetic model '" + name + "'";
  std::unique_ptr<GeographicLib::MagneticModel> model;
  try {
    model = std::make_unique<GeographicLib::MagneticModel>(name);
  } catch (const std::exception& e) {
    throw Error("its data is not installed in " + GeographicLib::MagneticModel::DefaultMagneticPath() +
                    " (install it with `geographiclib-get-magnetic " + name +
                    "` or use a constant field_ned): " + e.what(),
                where);
  }
  if (year < model->MinTime() || year > model->MaxTime())
    throw Error("year " + std::to_string(year) + " is outside the model's [" + std::to_string(model->MinTime()) +
                    ", " + std::to_string(model->MaxTime()) + "]",
                where);
  double east = 0, north = 0, up = 0;  // nT
  (*model)(year, latitude, longitude, altitude, east, north, up);
  return {north * 1e-9, east * 1e-9, -up * 1e-9};
}

Magnetometer::Magnetometer(std::string name, Mount mount, SensorTiming timing, MagnetometerParams params)
    : LockstepSensor(std::move(name), mount, timing), params_(std::move(params)) {
  Magnetometer::validate();
  const Eigen::Vector3d ned = params_.model.empty() ? params_.field_ned
                                                    : magnetic_model_field_ned(params_.model, params_.latitude,
                                                                               params_.longitude, params_.altitude,
                                                                               params_.year);
  field_world_ = params_.enu_from_world.transpose() * Eigen::Vector3d(ned.y(), ned.x(), -ned.z());
  bias_[0] = BiasProcess(params_.noise.noise, 0);
}

void Magnetometer::validate() const {
  Sensor::validate();
  const std::string where = "magnetometer '" + name() + "'";
  const MagnetometerParams& p = params_;
  if (!p.field_ned.allFinite()) throw Error("field_ned must be finite", where);
  const Eigen::Matrix3d& m = p.enu_from_world;
  if (!m.allFinite() || !(m * m.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-9) || !(m.determinant() > 0))
    throw Error("enu_from_world must be a rotation matrix", where);
  if (!p.model.empty()) {
    if (!(p.latitude >= -90 && p.latitude <= 90))
      throw Error("latitude must be in [-90, 90] deg, got " + std::to_string(p.latitude), where);
    if (!std::isfinite(p.longitude) || !std::isfinite(p.altitude) || !std::isfinite(p.year))
      throw Error("longitude, altitude and year must be finite", where);
  }
  p.noise.validate(where);
}

void Magnetometer::on_step(double t, const BodyState& body, const WorldView&) {
  const Eigen::Quaterniond sensor_to_world = body.pose.orientation * mount().pose.orientation;
  history_.add(t, sensor_to_world.conjugate() * field_world_);
}

Frame Magnetometer::make_frame(uint64_t k, const FilterContext& ctx) {
  using Part = TruthHistory<1>::Part;
  history_.process(bias_, ctx.stream);
  const Eigen::Vector3d truth = history_.average(ctx.start, ctx.end, Part::truth);
  const Eigen::Vector3d bias = history_.average(ctx.start, ctx.end, Part::bias);
  Frame f;
  f.channels.reserve(2);
  f.channels.push_back(
      vector_channel("field", apply_axis_model(params_.noise, truth, bias, ctx.stream, k, 0), "T"));
  f.channels.push_back(vector_channel("field_true", truth, "T"));
  history_.drop_before(frame_start(k + 1));
  return f;
}

}  // namespace sensorcl
