/* Device-visible parameter records of the sensors, shared by host and kernels.
 * Poses are row-major 3x4 sensor-to-world maps; the sensor frame is x forward,
 * y left, z up. Checked by kernels/layout_probe.cl like scene_types.h. */
#ifndef SENSORCL_KERNELS_SENSOR_TYPES_H
#define SENSORCL_KERNELS_SENSOR_TYPES_H
#include "shared.h"

SCL_NAMESPACE_BEGIN

/* A pinhole projection: pixel (u, v) (u right, v down, centres at +0.5) sees
 * the sensor-frame direction (1, -(u - cx) / fx, -(v - cy) / fy). */
typedef struct PinholeParams {
  float sensor_to_world[12];
  uint width;
  uint height;
  float fx;
  float fy;
  float cx;
  float cy;
  float max_range;
  uint pad;
} PinholeParams;

SCL_NAMESPACE_END

#define SCL_SENSOR_LAYOUT_FIELDS(X)                                                 \
  X(PinholeParams, sensor_to_world) X(PinholeParams, width) X(PinholeParams, height) \
  X(PinholeParams, fx) X(PinholeParams, fy) X(PinholeParams, cx) X(PinholeParams, cy) \
  X(PinholeParams, max_range)
#define SCL_SENSOR_LAYOUT_STRUCTS(X) X(PinholeParams)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::PinholeParams) == 80 && offsetof(sensorcl::PinholeParams, max_range) == 72);
#endif

#endif
