/* Device-visible records of the radar, shared by host and kernels
 * (sensors/radar.hpp states the model). */
#ifndef SENSORCL_KERNELS_RADAR_TYPES_H
#define SENSORCL_KERNELS_RADAR_TYPES_H
#include "shared.h"
#include "pose_types.h"

SCL_NAMESPACE_BEGIN

/* One frame. pose: sensor-to-world over the coherent processing interval
 * (the window); every ray is traced at its middle, and velocities are the
 * window's mean: sensor_velocity (world, m/s, of the sensor's origin) from
 * the host's double-precision poses, a moving instance's from its motion
 * record. Ray (a, e) - azimuth ray a = bin * rays_per_bin + j, elevation ray
 * e - points at azimuth -hfov/2 + hfov (a + 0.5) / (bins rays_per_bin) about
 * z from x towards y (anticlockwise seen from above) and at elevation
 * -vfov/2 + vfov (e + 0.5) / elevation_rays; it is element e (bins
 * rays_per_bin) + a of the per-ray buffers. */
typedef struct RadarDeviceParams {
  PoseWindow pose;
  float sensor_velocity[4];
  uint azimuth_bins;
  uint rays_per_bin;
  uint elevation_rays;
  uint max_detections; /* per azimuth bin */
  float hfov;
  float vfov;
  float min_range;
  float max_range;
  float range_resolution;    /* c / 2B, m */
  float velocity_resolution; /* lambda / (2 N T_c), m/s */
  float max_velocity;        /* lambda / (4 T_c): v_r folds into [-v_max, v_max) */
  uint doppler_bins;         /* 2 v_max / velocity_resolution, rounded */
  float gain_k_azimuth;      /* one-way power gain exp(-k_az az^2 - k_el el^2) */
  float gain_k_elevation;
  float noise_power;         /* sigma G^2 / R^4 of SNR 0 dB, m^-2 */
  float snr_threshold_db;
  float ray_solid_angle;     /* d_az d_el, sr at elevation 0 */
  float sigma_range;
  float sigma_azimuth;
  float sigma_elevation;
  float sigma_velocity;
  float sigma_rcs_db;
  float window;
  uint stream_lo;            /* the sensor's noise stream (kernels/philox.h) */
  uint stream_hi;
  uint frame_lo;
  uint frame_hi;
  uint raw_returns;          /* 1: write the per-ray "returns" channel */
  float rain_attenuation;    /* two-way power loss e^(-2 gamma R): gamma in 1/m (ITU-R P.838-3) */
  uint pad[3];
} RadarDeviceParams;

/* What stage 1 leaves per ray for the binning: range (+INFINITY: no
 * return), radial velocity (unfolded), RCS contribution sigma_i (m^2) and
 * received power sigma_i G^2 / R^4, and the surface's ids. */
typedef struct RadarRayReturn {
  float range;
  float radial_velocity;
  float rcs;
  float power;
  uint instance;
  uint class_id;
} RadarRayReturn;

SCL_NAMESPACE_END

/* Floats per detection of the "detections" channel, and where each lies:
 * x, y, z (sensor frame), range, azimuth, elevation, radial velocity, RCS
 * (dBsm), SNR (dB), valid (1; an empty slot holds 0 there, NaN elsewhere).
 * The kernel writes by these names and every host reader reads by them. */
#define SCL_RADAR_DET_X 0
#define SCL_RADAR_DET_Y 1
#define SCL_RADAR_DET_Z 2
#define SCL_RADAR_DET_RANGE 3
#define SCL_RADAR_DET_AZIMUTH 4
#define SCL_RADAR_DET_ELEVATION 5
#define SCL_RADAR_DET_VELOCITY 6
#define SCL_RADAR_DET_RCS 7
#define SCL_RADAR_DET_SNR 8
#define SCL_RADAR_DET_VALID 9
#define SCL_RADAR_DETECTION_FLOATS 10
/* Floats per ray of the optional "returns" channel (Chrono's layout): range,
 * azimuth, elevation, radial velocity, RCS contribution (m^2), instance. */
#define SCL_RADAR_RETURN_FLOATS 6
/* Rays one azimuth bin may hold (rays_per_bin x elevation_rays): the
 * binning kernel sorts them in private memory. */
#define SCL_RADAR_MAX_BIN_RAYS 256
#define SCL_RADAR_MAX_DETECTIONS 64

#define SCL_RADAR_LAYOUT_FIELDS(X)                                                               \
  X(RadarDeviceParams, pose) X(RadarDeviceParams, sensor_velocity) X(RadarDeviceParams, azimuth_bins) \
  X(RadarDeviceParams, doppler_bins) X(RadarDeviceParams, noise_power) X(RadarDeviceParams, sigma_rcs_db) \
  X(RadarDeviceParams, frame_hi) X(RadarDeviceParams, raw_returns) X(RadarDeviceParams, rain_attenuation)  \
  X(RadarRayReturn, range) X(RadarRayReturn, power) X(RadarRayReturn, class_id)
#define SCL_RADAR_LAYOUT_STRUCTS(X) X(RadarDeviceParams) X(RadarRayReturn)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::RadarDeviceParams) == 208 && offsetof(sensorcl::RadarDeviceParams, azimuth_bins) == 80 &&
              offsetof(sensorcl::RadarDeviceParams, raw_returns) == 188);
static_assert(sizeof(sensorcl::RadarRayReturn) == 24);
#endif

#endif
