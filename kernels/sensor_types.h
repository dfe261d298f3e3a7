/* Device-visible parameter records of the sensors, shared by host and kernels.
 * Poses are row-major 3x4 sensor-to-world maps; the sensor frame is x forward,
 * y left, z up. Checked by kernels/layout_probe.cl like scene_types.h. */
#ifndef SENSORCL_KERNELS_SENSOR_TYPES_H
#define SENSORCL_KERNELS_SENSOR_TYPES_H
#include "shared.h"
#include "lens.h"

SCL_NAMESPACE_BEGIN

/* The depth camera's launch: pose and lens (lens.h; rays of every camera
 * kind come from the same lens models). */
typedef struct DepthCameraLaunch {
  float sensor_to_world[12];
  LensParams lens;
  float max_range;
  uint pad[3];
} DepthCameraLaunch;

SCL_NAMESPACE_END

#define SCL_SENSOR_LAYOUT_FIELDS(X) \
  X(DepthCameraLaunch, sensor_to_world) X(DepthCameraLaunch, lens) X(DepthCameraLaunch, max_range)
#define SCL_SENSOR_LAYOUT_STRUCTS(X) X(DepthCameraLaunch)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::DepthCameraLaunch) == 128 && offsetof(sensorcl::DepthCameraLaunch, max_range) == 112);
#endif

#endif
