/* Primary rays of every camera kind (colour, depth): one image tile per
 * packet, directions from the lens models of lens.h. Device code only;
 * include after raycast.h. */
#ifndef SENSORCL_KERNELS_CAMERA_RAYS_H
#define SENSORCL_KERNELS_CAMERA_RAYS_H
#include "lens.h"
#include "pose.h"

/* The sensor-frame direction of sample (su, sv) of an sw x sh grid: read
 * from `table` (3 floats per sample, row-major) where the camera keeps one
 * (camera_lens_table in camera.cl fills it with this same evaluation),
 * else scl_lens_direction of the sample's image point. */
SCL_INLINE LensDir scl_camera_lens_dir(const LensParams* lens, global const float* table, uint su, uint sv, uint sw,
                                       float inv_s) {
  if (table) {
    const global float* t = table + ((size_t)sv * sw + su) * 3;
    LensDir d;
    d.x = t[0], d.y = t[1], d.z = t[2];
    return d;
  }
  return scl_lens_direction(lens, ((float)su + 0.5f) * inv_s, ((float)sv + 0.5f) * inv_s);
}

/* The packet of the tile at sample (tx, ty) of an sw x sh grid of samples;
 * sample (su, sv) sits at image point ((su + 0.5) inv_s, (sv + 0.5) inv_s).
 * `table`: the lens directions of every sample, or 0 (scl_camera_lens_dir).
 * `m` is the sensor-to-world pose (row-major 3x4). Fills the lanes' world
 * directions (dx, dy, dz, for shading) and their tmax (-INFINITY outside the
 * grid, so such lanes never hit). */
SCL_INLINE RayPacket scl_camera_rays(const float* m, const LensParams* lens, global const float* table, uint tx,
                                     uint ty, uint sw, uint sh, float inv_s, float max_range, float* dx, float* dy,
                                     float* dz, float* tmax) {
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint su = tx + (uint)(l % SCL_TILE_W), sv = ty + (uint)(l / SCL_TILE_W);
    const LensDir d = scl_camera_lens_dir(lens, table, min(su, sw - 1), min(sv, sh - 1), sw, inv_s);
    dx[l] = m[0] * d.x + m[1] * d.y + m[2] * d.z;
    dy[l] = m[4] * d.x + m[5] * d.y + m[6] * d.z;
    dz[l] = m[8] * d.x + m[9] * d.y + m[10] * d.z;
    tmax[l] = (su < sw && sv < sh) ? max_range : -INFINITY;
  }
  RayPacket r;
  r.ox = (realN)(m[3]);
  r.oy = (realN)(m[7]);
  r.oz = (realN)(m[11]);
  r.dx = SCL_LOADN(dx);
  r.dy = SCL_LOADN(dy);
  r.dz = SCL_LOADN(dz);
  r.tmin = (realN)(0.0f);
  return r;
}

/* As scl_camera_rays, for a sensor moving over an exposure: lane l is fired
 * at fraction f[l] of it, from the pose interpolated there. Fills the lanes'
 * origins too (ox, oy, oz). */
SCL_INLINE RayPacket scl_camera_rays_timed(const PoseWindow* pose, const LensParams* lens, global const float* table,
                                           uint tx, uint ty, uint sw, uint sh, float inv_s, float max_range,
                                           const float* f, float* ox, float* oy, float* oz, float* dx, float* dy,
                                           float* dz, float* tmax) {
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint su = tx + (uint)(l % SCL_TILE_W), sv = ty + (uint)(l / SCL_TILE_W);
    const LensDir d = scl_camera_lens_dir(lens, table, min(su, sw - 1), min(sv, sh - 1), sw, inv_s);
    const PoseAt1 p = scl_pose_at1(*pose, f[l]);
    dx[l] = d.x, dy[l] = d.y, dz[l] = d.z;
    scl_rotate1(p.qx, p.qy, p.qz, p.qw, &dx[l], &dy[l], &dz[l]);
    ox[l] = p.px, oy[l] = p.py, oz[l] = p.pz;
    tmax[l] = (su < sw && sv < sh) ? max_range : -INFINITY;
  }
  RayPacket r;
  r.ox = SCL_LOADN(ox);
  r.oy = SCL_LOADN(oy);
  r.oz = SCL_LOADN(oz);
  r.dx = SCL_LOADN(dx);
  r.dy = SCL_LOADN(dy);
  r.dz = SCL_LOADN(dz);
  r.tmin = (realN)(0.0f);
  return r;
}

#endif
