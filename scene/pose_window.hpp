#pragma once
// Host side of the poses kernels read (kernels/pose_types.h): the one place a
// double-precision Pose becomes the floats of a device record.
#include "sensorcl/engine/dynamics.hpp"
#include "sensorcl/kernels/pose_types.h"

namespace sensorcl {

// start and end of a collection window; end's quaternion is put in start's
// hemisphere so that the kernels' normalised lerp takes the short way.
PoseWindow pose_window(const Pose& start, const Pose& end);

// Row-major 3x4 pose-to-world map, for kernels that see one instant.
void write_pose_matrix(const Pose& pose, float* m);

}  // namespace sensorcl
