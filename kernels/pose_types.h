/* A rigid pose over a collection window, shared by host and kernels: the one
 * record of it, for sensors (the lidar's scan, the camera's exposure) and for
 * moving instances alike. Object-to-world position and unit quaternion (xyzw)
 * at the window's start and end, both quaternions in one hemisphere so that
 * the kernels' normalised lerp takes the short way. The host packs it with
 * pose_window() (scene/pose_window.hpp); kernels read it with scl_pose_at
 * (kernels/pose.h) at the fraction of the window of each sample. */
#ifndef SENSORCL_KERNELS_POSE_TYPES_H
#define SENSORCL_KERNELS_POSE_TYPES_H
#include "shared.h"

SCL_NAMESPACE_BEGIN

typedef struct PoseWindow {
  float position_start[4];
  float rotation_start[4];
  float position_end[4];
  float rotation_end[4];
} PoseWindow;

SCL_NAMESPACE_END

#define SCL_POSE_LAYOUT_FIELDS(X) X(PoseWindow, position_start) X(PoseWindow, rotation_start) \
  X(PoseWindow, position_end) X(PoseWindow, rotation_end)
#define SCL_POSE_LAYOUT_STRUCTS(X) X(PoseWindow)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::PoseWindow) == 64 && offsetof(sensorcl::PoseWindow, rotation_end) == 48);
#endif

#endif
