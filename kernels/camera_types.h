/* Parameter record of the shaded camera (sensors/camera.hpp, kernels/camera.cl),
 * shared by host and kernel; passed by value as one kernel argument.
 * Checked by kernels/layout_probe.cl through SCL_CAMERA_LAYOUT_*. */
#ifndef SENSORCL_KERNELS_CAMERA_TYPES_H
#define SENSORCL_KERNELS_CAMERA_TYPES_H
#include "shared.h"
#include "lens.h"
#include "pose_types.h"

#define SCL_CAMERA_MAX_LIGHTS 4
#define SCL_LIGHT_DIRECTIONAL 0u
#define SCL_LIGHT_POINT 1u
/* Philox draw index of the shutter-time rotation (kind 0xC3 in the draw
 * layout of sensors/camera_filters.hpp), element = output pixel index. */
#define SCL_CAMERA_SHUTTER_DRAW 0xC3000000u
/* The camera's output channels as bits (CameraParams::channels); camera.cl is
 * built per set (-DSCL_CAMERA_OUTPUTS) and writes only those. */
#define SCL_CAMERA_OUT_COLOR 1u
#define SCL_CAMERA_OUT_DEPTH 2u
#define SCL_CAMERA_OUT_NORMAL 4u
#define SCL_CAMERA_OUT_INSTANCE 8u
#define SCL_CAMERA_OUT_CLASS 16u
#define SCL_CAMERA_OUT_ALL 31u

SCL_NAMESPACE_BEGIN

/* Directional: v = unit direction the light travels (world), rgb = irradiance
 * on a surface facing it (W/m^2 per channel, or any linear unit).
 * Point: v = position (world, m), rgb = intensity; irradiance rgb / d^2. */
typedef struct CameraLight {
  float v[3];
  uint type; /* SCL_LIGHT_* */
  float rgb[3];
  float pad;
} CameraLight;

typedef struct CameraKernelParams {
  float sensor_to_world[12]; /* row-major 3x4 at the frame start */
  LensParams lens;           /* of the OUTPUT image (width x height) */
  CameraLight lights[SCL_CAMERA_MAX_LIGHTS];
  float ambient[3];
  uint light_count;
  float sky[3];
  float max_range;
  uint width;      /* output image, px */
  uint height;
  uint supersample; /* s >= 1: the kernel traces (s width) x (s height) samples */
  float shadow_eps; /* relative offset of shadow-ray origins (times (1 + t)) */
  /* Exposure (timed != 0): sensor-to-world pose over it and the Philox
   * keying of the sample times. timed == 0: one instant, sensor_to_world. */
  PoseWindow pose;
  uint timed;
  uint stream_lo; /* the sensor's noise stream (kernels/philox.h) */
  uint stream_hi;
  uint frame_lo;
  uint frame_hi;
  /* Fog (Koschmieder): a sample at distance d is c e^(-k d) + fog_rgb (1 -
   * e^(-k d)), the sky fog_rgb; fog_extinction 0: clear. */
  float fog_extinction;
  float fog_rgb[3];
  uint pad[3];
} CameraKernelParams;

SCL_NAMESPACE_END

#define SCL_CAMERA_LAYOUT_FIELDS(X)                                                          \
  X(CameraLight, v) X(CameraLight, type) X(CameraLight, rgb)                                \
  X(CameraKernelParams, sensor_to_world) X(CameraKernelParams, lens) X(CameraKernelParams, lights)            \
  X(CameraKernelParams, ambient) X(CameraKernelParams, light_count) X(CameraKernelParams, sky)                \
  X(CameraKernelParams, max_range) X(CameraKernelParams, width) X(CameraKernelParams, height)                 \
  X(CameraKernelParams, supersample) X(CameraKernelParams, shadow_eps)                      \
  X(CameraKernelParams, pose)                                                              \
  X(CameraKernelParams, timed) X(CameraKernelParams, stream_lo)  \
  X(CameraKernelParams, stream_hi) X(CameraKernelParams, frame_lo) X(CameraKernelParams, frame_hi)       \
  X(CameraKernelParams, fog_extinction) X(CameraKernelParams, fog_rgb)
#define SCL_CAMERA_LAYOUT_STRUCTS(X) X(CameraLight) X(CameraKernelParams)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::CameraLight) == 32);
static_assert(sizeof(sensorcl::CameraKernelParams) == 48 + 64 + 128 + 48 + 64 + 48 && offsetof(sensorcl::CameraKernelParams, lens) == 48 &&
              offsetof(sensorcl::CameraKernelParams, lights) == 112 && offsetof(sensorcl::CameraKernelParams, shadow_eps) == 284 &&
              offsetof(sensorcl::CameraKernelParams, pose) == 288 && offsetof(sensorcl::CameraKernelParams, timed) == 352 &&
              offsetof(sensorcl::CameraKernelParams, frame_hi) == 368 &&
              offsetof(sensorcl::CameraKernelParams, fog_rgb) == 376);
#endif

#endif
