#pragma once
/* Radar - an FMCW automotive radar: ray-traced returns with RCS and Doppler
 * (ego motion included), summed into range x azimuth x Doppler bins, and
 * detections above an SNR threshold (kernels/radar.cl is the model).
 *
 * | parameter            | unit | default   | meaning                                             |
 * |----------------------|------|-----------|-----------------------------------------------------|
 * | frequency            | Hz   | 76.5e9    | carrier: wavelength lambda = c / f                   |
 * | bandwidth            | Hz   | 1e9       | chirp sweep B: range resolution dR = c / 2B          |
 * | chirp_time           | s    | 50e-6     | chirp repetition T_c: v_max = lambda / (4 T_c)       |
 * | chirps               | -    | 128       | chirps N per frame: dv = lambda / (2 N T_c), N Doppler bins |
 * | hfov, vfov           | rad  | 90°, 10°  | field of view, centred on +x                         |
 * | azimuth_resolution   | rad  | 2°        | azimuth bin width (about one beam width)             |
 * | rays_per_bin         | -    | 8         | azimuth rays per bin (oversampling)                  |
 * | elevation_rays       | -    | 8         | rays over vfov                                       |
 * | min_range/max_range  | m    | 0.5 / 150 | returns outside are dropped                          |
 * | beamwidth_az/el      | rad  | 0 (= fov) | half-power width of the antenna's one-way gain       |
 * | reference_rcs_dbsm   | dBsm | 10        | a target of this RCS on boresight ...                |
 * | reference_range      | m    | 150       | ... at this range has SNR = snr_threshold_db         |
 * | snr_threshold_db     | dB   | 12        | detection threshold                                  |
 * | max_detections       | -    | 8         | per azimuth bin, the strongest kept                  |
 * | raw_returns          | -    | false     | also output every ray's return ("returns")           |
 * | noise                | m, rad, m/s, dB | 0 | Gaussian sigma of range, azimuth, elevation, velocity, RCS |
 *
 * Rays: an azimuth x elevation grid over the field of view, rays_per_bin
 * per azimuth bin. Ray (a, e) of azimuth az, elevation el meeting a surface
 * at range R with incidence theta contributes
 *   sigma_i = rho R^2 dOmega cos^n(theta),   dOmega = d_az d_el cos(el)
 *   P_i     = sigma_i G(az, el)^2 / R^4,      G = exp(-4 ln 2 (az^2 / bw_az^2 + el^2 / bw_el^2))
 * with rho and n the material's radar_reflectivity and radar_exponent
 * (scene/mesh.hpp): so a surface's RCS is rho x its area seen square-on x
 * the lobe - a plate of area A turned by theta gives rho A cos^(n+1)(theta),
 * a sphere of radius a gives rho pi a^2 2 / (n + 2) (tests/test_radar.cpp).
 * A large n makes smooth ground return little at grazing incidence. To give
 * a surface a physical RCS law, set rho (a plate's coherent 4 pi A / lambda^2
 * per square metre, say).
 *
 * Doppler: each ray's radial velocity v_r = (v_point - v_sensor) . u, u the
 * unit direction, d(range)/dt: negative approaching. v_sensor is the
 * sensor origin's mean velocity over its window (the coherent processing
 * interval), so the mount's lever arm on a turning body is in it; v_point is
 * a moving instance's point velocity over that window (static scenery: 0,
 * so a moving radar sees it at -v_sensor . u). A window of 0 in the timing
 * is replaced by N T_c; rays are traced at the window's middle.
 *
 * Rain (the scene's Atmosphere): received power x e^(-2 gamma R), gamma the
 * ITU-R P.838-3 specific attenuation at the radar's frequency
 * (rain_attenuation_db_per_km(), scene/atmosphere.hpp); the inferred RCS and
 * the SNR fall with it, as a real radar's do.
 *
 * Detections, per azimuth bin: returns fall into cells (floor(R / dR), v_r
 * folded into [-v_max, v_max) in bins of dv). A cell whose summed power
 * clears the noise floor by snr_threshold_db, and has no stronger
 * neighbour (range and Doppler +-1, Doppler wrapping), is a detection: so
 * two targets in one or neighbouring cells give one, two cells apart two.
 * It reports power-weighted range, azimuth, elevation and v_r, the RCS the
 * radar infers (P R^4 / G^2, in dBsm), the SNR, and the ids of its strongest
 * ray; then the noise. The noise floor: the reference target at the
 * reference range on boresight has exactly the threshold SNR.
 *
 * Outputs:
 *   "detections"  a list of azimuth_bins x max_detections elements of 10
 *                 floats: x, y, z (sensor frame), range, azimuth, elevation,
 *                 radial velocity, RCS (dBsm), SNR (dB), valid (0 or 1),
 *                 unit "m,m,m,m,rad,rad,m/s,dBsm,dB,1"; bin b's detections in
 *                 elements b max_detections.., valid first, nearest first
 *   "instance", "class"  uint32 per element: the strongest ray's Scene
 *                 instance index and class id; kNoId where not valid
 *   "returns"     (raw_returns) a list of rays of 6 floats: range (NaN: no
 *                 return), azimuth, elevation, v_r (unfolded), sigma_i (m^2),
 *                 instance (-1: none) - Chrono::Sensor's layout
 * Azimuth is anticlockwise from +x seen from above (towards +y).
 * radar_detections() extracts the valid detections.
 */
#include <cstdint>
#include <memory>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/sensor.hpp"

namespace sensorcl {

struct SENSORCL_API RadarNoise {
  double range = 0;      // m
  double azimuth = 0;    // rad
  double elevation = 0;  // rad
  double velocity = 0;   // m/s
  double rcs_db = 0;     // dB
};

struct SENSORCL_API RadarParams {
  double frequency = 76.5e9;
  double bandwidth = 1e9;
  double chirp_time = 50e-6;
  uint32_t chirps = 128;
  double hfov = 1.5707963267948966;
  double vfov = 0.17453292519943295;
  double azimuth_resolution = 0.03490658503988659;
  uint32_t rays_per_bin = 8;
  uint32_t elevation_rays = 8;
  double min_range = 0.5;
  double max_range = 150.0;
  double beamwidth_azimuth = 0.0;    // 0: hfov
  double beamwidth_elevation = 0.0;  // 0: vfov
  double reference_rcs_dbsm = 10.0;
  double reference_range = 150.0;
  double snr_threshold_db = 12.0;
  uint32_t max_detections = 8;
  bool raw_returns = false;
  RadarNoise noise;

  double wavelength() const;
  double range_resolution() const;     // c / 2B
  double max_velocity() const;         // lambda / (4 T_c)
  double velocity_resolution() const;  // lambda / (2 N T_c)
  uint32_t azimuth_bins() const;       // round(hfov / azimuth_resolution), >= 1
};

// Presets with published figures are the scenario presets "ARS408-far" and
// "ARS408-near" (sensors/scenario/presets.cpp, `sensorcl presets`).

struct SENSORCL_API RadarDetection {
  float x, y, z;  // sensor frame, m
  float range, azimuth, elevation;
  float radial_velocity;  // m/s, negative approaching
  float rcs_dbsm, snr_db;
  uint32_t instance = kNoId, class_id = kNoId;
  uint32_t element = 0;  // its index in the frame's "detections" (and "cluster") channel
};
// The frame's valid detections, bin by bin. Throws sensorcl::Error for a
// frame without a "detections" channel of 10 floats per element.
SENSORCL_API std::vector<RadarDetection> radar_detections(const Frame& frame);

class SENSORCL_API Radar : public RayTracedSensor {
public:
  Radar(std::string name, Mount mount, SensorTiming timing, RadarParams params);
  ~Radar() override;

  void validate() const override;
  uint64_t rays_per_frame() const override;
  bool samples_window() const override { return true; }
  void generate(DeviceFrame& out, const RenderContext& ctx) override;

  const RadarParams& params() const { return params_; }

private:
  struct DeviceState;  // kernels and per-ray buffer of one device (radar.cpp)
  RadarParams params_;
  std::unique_ptr<DeviceState> device_;
};

}  // namespace sensorcl
