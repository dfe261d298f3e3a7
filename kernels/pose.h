/* Poses over a collection window, for kernels whose rays fire at different
 * moments of it (rolling lidar scans, camera exposures). Device code only;
 * include after raycast.h. */
#ifndef SENSORCL_KERNELS_POSE_H
#define SENSORCL_KERNELS_POSE_H

/* v rotated by the unit quaternion q = (x, y, z, w). */
SCL_INLINE void scl_quat_rotate(const float* q, const float* v, float* out) {
  const float tx = 2.0f * (q[1] * v[2] - q[2] * v[1]);
  const float ty = 2.0f * (q[2] * v[0] - q[0] * v[2]);
  const float tz = 2.0f * (q[0] * v[1] - q[1] * v[0]);
  out[0] = v[0] + q[3] * tx + (q[1] * tz - q[2] * ty);
  out[1] = v[1] + q[3] * ty + (q[2] * tx - q[0] * tz);
  out[2] = v[2] + q[3] * tz + (q[0] * ty - q[1] * tx);
}

/* Pose at fraction f of a window: position lerped, rotation normalised-lerped
 * (the host puts both quaternions in one hemisphere), as sensors that fire across a collection window see it. */
SCL_INLINE void scl_pose_at(const float* p0, const float* q0, const float* p1, const float* q1, float f,
                            float* pos, float* q) {
  float n = 0.0f;
  for (int k = 0; k < 4; ++k) {
    if (k < 3) pos[k] = p0[k] + f * (p1[k] - p0[k]);
    q[k] = q0[k] + f * (q1[k] - q0[k]);
    n += q[k] * q[k];
  }
  n = rsqrt(n);
  for (int k = 0; k < 4; ++k) q[k] *= n;
}

#endif
