#pragma once
// Gps: a GNSS receiver fix at the mount point, a lockstep sensor (report
// section 5).
//
// Local frame: the simulation's world frame is a local tangent plane at the
// reference origin (latitude, longitude, altitude on WGS84); by default
// world x = east, y = north, z = up (enu_from_world = identity; another
// rotation maps other world axes onto east-north-up).
//
// Per frame: the mount point's world position (body pose * mount.position;
// the mount orientation is ignored) is averaged over the collection window
// (TruthHistory's rule, sensors/noise_models.hpp), mapped to ENU metres, the
// noise is added there - white Gaussian per axis (sigma east, north, up),
// optionally a first-order Gauss-Markov bias per axis (slowly wandering
// fixes), a random walk and a constant bias - and only then the noisy ENU
// point is converted to geodetic coordinates with
// GeographicLib::LocalCartesian (exact, via ECEF), so the noise keeps its
// metric distribution far from the equator. Philox element 0.
//
// Channels (each 1 x 1 element; type, components, Channel::unit):
//   "latitude"   float64, 1, "deg"  WGS84 geodetic
//   "longitude"  float64, 1, "deg"  in [-180, 180)
//   "altitude"   float64, 1, "m"    above the WGS84 ellipsoid
//   "time"       float64, 1, "s"    the time of the fix: the window midpoint
//   "enu"        float32, 3, "m"    the noisy fix in local metres (east, north, up)
//   "enu_true"   float32, 3, "m"    the window-averaged truth, local metres
// gps_value(frame, "latitude") reads one of the float64 channels.
#include <memory>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/sensor.hpp"
#include "sensorcl/sensors/noise_models.hpp"

namespace GeographicLib {
class LocalCartesian;
}

namespace sensorcl {

struct SENSORCL_API GpsParams {
  // Reference origin of the local frame. Default: Natick, Massachusetts
  // (the reference location of the magnetometer's default field).
  double latitude = 42.283;   // deg, [-90, 90]
  double longitude = -71.35;  // deg, [-180, 180]
  double altitude = 0;        // m above the WGS84 ellipsoid
  Eigen::Matrix3d enu_from_world = Eigen::Matrix3d::Identity();  // a rotation
  NoiseParams noise;  // metres, axes (east, north, up)
};

class SENSORCL_API Gps : public LockstepSensor {
public:
  // Throws sensorcl::Error for bad timing or parameters (latitude outside
  // +-90 deg, negative sigmas or time constants, ...).
  Gps(std::string name, Mount mount, SensorTiming timing, GpsParams params = {});
  ~Gps() override;
  void validate() const override;
  const GpsParams& params() const { return params_; }

  void on_step(double t, const BodyState& body, const WorldView& world) override;
  Frame make_frame(uint64_t k, const FilterContext& ctx) override;

  // ENU metres of the local frame <-> geodetic (deg, deg, m).
  Eigen::Vector3d to_geodetic(const Eigen::Vector3d& enu) const;
  Eigen::Vector3d to_enu(const Eigen::Vector3d& geodetic) const;

private:
  GpsParams params_;
  std::unique_ptr<GeographicLib::LocalCartesian> local_;
  TruthHistory<1> history_;
  BiasProcess bias_[1];
};

// The value of the float64 channel `name` of a GPS frame. Throws
// sensorcl::Error if the channel is missing or not one float64.
SENSORCL_API double gps_value(const Frame& frame, const char* name);

}  // namespace sensorcl
