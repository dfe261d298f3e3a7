/* The pose of a PoseWindow (pose_types.h) at fraction f of its window, and
 * rotations by it: position lerped, rotation normalised-lerped. Device code
 * only; raycast.h includes it.
 *
 * Written once over the lane type T by SCL_DEFINE_POSE_AT(T, suffix):
 * scl_pose_at1 / scl_rotate1 on float for one ray (sensor rays, normals at
 * shade time), scl_pose_atN / scl_rotateN on realN for a packet meeting a
 * moving instance during traversal. The arithmetic is the same in both, so a
 * sample's pose does not depend on which path asks. */
#ifndef SENSORCL_KERNELS_POSE_H
#define SENSORCL_KERNELS_POSE_H
#include "pose_types.h"

#define SCL_DEFINE_POSE_AT(T, N)                                                                    \
  typedef struct PoseAt##N {                                                                        \
    T px, py, pz, qx, qy, qz, qw;                                                                   \
  } PoseAt##N;                                                                                      \
                                                                                                    \
  SCL_INLINE PoseAt##N scl_pose_at##N(const PoseWindow w, T f) {                                   \
    PoseAt##N p;                                                                                    \
    p.px = w.position_start[0] + f * (w.position_end[0] - w.position_start[0]);                     \
    p.py = w.position_start[1] + f * (w.position_end[1] - w.position_start[1]);                     \
    p.pz = w.position_start[2] + f * (w.position_end[2] - w.position_start[2]);                     \
    p.qx = w.rotation_start[0] + f * (w.rotation_end[0] - w.rotation_start[0]);                     \
    p.qy = w.rotation_start[1] + f * (w.rotation_end[1] - w.rotation_start[1]);                     \
    p.qz = w.rotation_start[2] + f * (w.rotation_end[2] - w.rotation_start[2]);                     \
    p.qw = w.rotation_start[3] + f * (w.rotation_end[3] - w.rotation_start[3]);                     \
    const T inv = rsqrt(p.qx * p.qx + p.qy * p.qy + p.qz * p.qz + p.qw * p.qw);                     \
    p.qx *= inv, p.qy *= inv, p.qz *= inv, p.qw *= inv;                                             \
    return p;                                                                                       \
  }                                                                                                 \
                                                                                                    \
  /* (x, y, z) rotated by the unit quaternion (qx, qy, qz, qw); its conjugate                     \
   * (-qx, -qy, -qz, qw) rotates back. */                                                          \
  SCL_INLINE void scl_rotate##N(T qx, T qy, T qz, T qw, T* x, T* y, T* z) {                        \
    const T tx = 2.0f * (qy * *z - qz * *y), ty = 2.0f * (qz * *x - qx * *z),                       \
            tz = 2.0f * (qx * *y - qy * *x);                                                        \
    const T rx = *x + qw * tx + (qy * tz - qz * ty);                                                \
    const T ry = *y + qw * ty + (qz * tx - qx * tz);                                                \
    const T rz = *z + qw * tz + (qx * ty - qy * tx);                                                \
    *x = rx, *y = ry, *z = rz;                                                                      \
  }

SCL_DEFINE_POSE_AT(float, 1)
SCL_DEFINE_POSE_AT(realN, N)

#endif
