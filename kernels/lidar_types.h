/* Device-visible records of the lidar, shared by host and kernels. */
#ifndef SENSORCL_KERNELS_LIDAR_TYPES_H
#define SENSORCL_KERNELS_LIDAR_TYPES_H
#include "shared.h"
#include "pose_types.h"

SCL_NAMESPACE_BEGIN

/* One scan. pose: sensor-to-world over the window; column i fires at
 * fraction i / columns of it, from the pose there, and meets moving
 * instances at their pose of that moment. Column i points at azimuth
 * s (-hfov/2 + hfov (i + 0.5) / columns) about the sensor's z axis, from x
 * (forward) towards y (left), s = -1 when clockwise is 1 (seen from above),
 * else +1 (docs/conventions.md); channel j at elevation elevations[j]. */
typedef struct LidarDeviceParams {
  PoseWindow pose;
  uint columns;
  uint channels;
  uint samples;           /* per beam: (2r - 1)^2 */
  uint return_mode;       /* SCL_RETURN_* */
  float hfov;
  float min_range;
  float max_range;
  float range_resolution; /* samples closer than this in range form one echo */
  float sigma_range;
  float sigma_intensity;
  float sigma_azimuth;
  float sigma_elevation;
  float intensity_threshold;
  float falloff_range;    /* > 0: intensity *= min(1, (falloff_range / range)^2) */
  uint stream_lo;         /* the sensor's noise stream (kernels/philox.h) */
  uint stream_hi;
  uint frame_lo;
  uint frame_hi;
  uint clockwise;         /* 1: azimuth falls with the column, 0: it rises */
  float extinction;       /* atmosphere's alpha, 1/m: echo power x e^(-2 alpha range) */
  float fog_step;         /* fog table: entry i for a hard target at range i fog_step */
  uint fog_entries;       /* 0: no fog */
  float fog_threshold;    /* weaker fog and precipitation returns are noise */
  uint precip_entries;    /* precipitation table (same grid as the fog's); 0: none */
  float precip_lambda;    /* its particles' size scale: N(D) ~ e^(-lambda D), 1/mm */
  uint pad[3];
} LidarDeviceParams;

/* One sample ray of a beam, relative to the beam axis: cosine and sine of
 * its angular offsets (precomputed: no trigonometry per ray) and its share of
 * the beam's power (the shares of a beam add up to 1). */
typedef struct LidarSample {
  float cos_d_azimuth;
  float sin_d_azimuth;
  float cos_d_elevation;
  float sin_d_elevation;
  float power;
  float pad[3];
} LidarSample;

/* The strongest fog (soft) return a beam sees before its hard target, as
 * an apparent intensity (the lidar's intensity unit) and its range
 * (sensors/lidar.cpp, lidar_fog_table()). */
typedef struct LidarFogPeak {
  float intensity;
  float range;
} LidarFogPeak;

/* Precipitation seen by a beam, at range i fog_step (sensors/lidar.cpp,
 * lidar_precipitation_table()): the expected number of detectable particles
 * the beam meets before that range, the smallest detectable diameter there
 * (mm), the beam's cross-section there (m^2), and the apparent intensity of
 * a particle that would fill it. */
typedef struct LidarPrecipEntry {
  float count;
  float min_diameter;
  float beam_area;
  float full_intensity;
} LidarPrecipEntry;

/* Cosine and sine of an angle: per column (azimuth) and channel (elevation). */
typedef struct CosSin {
  float c;
  float s;
} CosSin;

SCL_NAMESPACE_END

#define SCL_RETURN_STRONGEST 0u
#define SCL_RETURN_FIRST 1u
#define SCL_RETURN_LAST 2u
#define SCL_RETURN_MEAN 3u
#define SCL_RETURN_DUAL 4u
/* Ids of a sample ray's surface: uints per sample of the stage-1 id buffer
 * (Scene instance index, class_id). */
#define SCL_LIDAR_SAMPLE_IDS 2
/* Floats per point of the dense point channel ("points", sensors/lidar.hpp),
 * and of the device's "xyz" that the host completes into it. */
#define SCL_LIDAR_POINT_FLOATS 8
#define SCL_LIDAR_DEVICE_POINT_FLOATS 3
#define SCL_LIDAR_MAX_SAMPLES 121

#define SCL_LIDAR_LAYOUT_FIELDS(X)                                                          \
  X(LidarDeviceParams, pose) X(LidarDeviceParams, columns)       \
  X(LidarDeviceParams, return_mode) X(LidarDeviceParams, hfov) X(LidarDeviceParams, range_resolution)         \
  X(LidarDeviceParams, sigma_elevation) X(LidarDeviceParams, falloff_range) X(LidarDeviceParams, frame_hi)           \
  X(LidarDeviceParams, clockwise) X(LidarDeviceParams, extinction) X(LidarDeviceParams, fog_threshold)         \
  X(LidarDeviceParams, precip_lambda) X(LidarPrecipEntry, beam_area) X(LidarPrecipEntry, full_intensity)         \
  X(LidarSample, cos_d_azimuth) X(LidarSample, power) X(CosSin, s) X(LidarFogPeak, range)
#define SCL_LIDAR_LAYOUT_STRUCTS(X) X(LidarDeviceParams) X(LidarSample) X(CosSin) X(LidarFogPeak) X(LidarPrecipEntry)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::LidarDeviceParams) == 176 && offsetof(sensorcl::LidarDeviceParams, frame_hi) == 132 &&
              offsetof(sensorcl::LidarDeviceParams, clockwise) == 136 &&
              offsetof(sensorcl::LidarDeviceParams, fog_threshold) == 152);
static_assert(sizeof(sensorcl::LidarFogPeak) == 8 && sizeof(sensorcl::LidarPrecipEntry) == 16);
static_assert(sizeof(sensorcl::LidarSample) == 32 && sizeof(sensorcl::CosSin) == 8);
#endif

#endif
