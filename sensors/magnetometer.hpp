#pragma once
// Magnetometer: the geomagnetic field vector in the sensor frame, a lockstep
// sensor.
//
// The field is constant over the simulated area, given in north-east-down
// (NED) tesla at the reference location. The world frame is east-north-up by
// default (as the GPS's local frame; enu_from_world maps other axes), so the
// world-frame field is enu_from_world^T * (B_east, B_north, -B_down), rotated
// into the sensor frame by (R_body * R_mount)^T.
//
// Default field: WMM2025 at Natick, Massachusetts (42.283 deg N, 71.35 deg W,
// 1000 m above the ellipsoid) on 2028-07-04, as given by the MathWorks
// `wrldmagm` documentation example: X (north) 20139 nT, Y (east) -4905 nT,
// Z (down) 46532 nT (|B| 50940 nT, declination -13.69 deg, inclination
// 65.99 deg). At the ground the field is ~0.05 % stronger (r^-3 over 1 km).
//
// Optionally GeographicLib's MagneticModel (e.g. "wmm2025") evaluates the
// field once at (latitude, longitude, altitude, year) - only if its data
// files are installed (MagneticModel::DefaultMagneticPath(), e.g.
// /usr/share/GeographicLib/magnetic; `geographiclib-get-magnetic wmm2025`).
// Otherwise the constructor throws a sensorcl::Error that says so; check
// first with magnetic_model_available(). They are NOT installed on the
// development machine of this project, so the constant default is what the
// samples use.
//
// Frames: "field" 3 float32 components (1 x 1 element), unit "T" (tesla),
// sensor frame, after the error model
// (AxisParams, as the IMU's channels: scale, bias processes, white noise,
// saturation); "field_true" the window-averaged truth. Philox element 0.
#include <string>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/sensors/noise_models.hpp"

namespace sensorcl {

struct SENSORCL_API MagnetometerParams {
  Eigen::Vector3d field_ned = {20139e-9, -4905e-9, 46532e-9};   // tesla (north, east, down)
  Eigen::Matrix3d enu_from_world = Eigen::Matrix3d::Identity();  // a rotation
  // If not empty: the field comes from GeographicLib::MagneticModel(model)
  // at this location and time instead of field_ned.
  std::string model;
  double latitude = 42.283, longitude = -71.35, altitude = 1000, year = 2028.5;
  AxisParams noise;  // tesla
};

class SENSORCL_API Magnetometer : public LockstepSensor {
public:
  Magnetometer(std::string name, Mount mount, SensorTiming timing, MagnetometerParams params = {});
  void validate() const override;
  const MagnetometerParams& params() const { return params_; }
  // The field in use, world frame, tesla.
  const Eigen::Vector3d& field_world() const { return field_world_; }

  void on_step(double t, const BodyState& body, const WorldView& world) override;
  Frame make_frame(uint64_t k, const FilterContext& ctx) override;

private:
  MagnetometerParams params_;
  Eigen::Vector3d field_world_;
  TruthHistory<1> history_;
  BiasProcess bias_[1];
};

// Whether GeographicLib's magnetic model `name` has its data installed.
SENSORCL_API bool magnetic_model_available(const std::string& name);
// The field of model `name` (tesla, north-east-down); sensorcl::Error if the
// data is not installed or the inputs are out of the model's range.
SENSORCL_API Eigen::Vector3d magnetic_model_field_ned(const std::string& name, double latitude, double longitude,
                                         double altitude, double year);

}  // namespace sensorcl
