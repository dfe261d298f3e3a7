/* Primary rays of every camera kind (colour, depth): one image tile per
 * packet, directions from the lens models of lens.h. Device code only;
 * include after raycast.h. */
#ifndef SENSORCL_KERNELS_CAMERA_RAYS_H
#define SENSORCL_KERNELS_CAMERA_RAYS_H
#include "lens.h"
#include "pose.h"

/* The packet of the tile at sample (tx, ty) of an sw x sh grid of samples;
 * sample (su, sv) sits at image point ((su + 0.5) inv_s, (sv + 0.5) inv_s).
 * `m` is the sensor-to-world pose (row-major 3x4). Fills the lanes' world
 * directions (dx, dy, dz, for shading) and their tmax (-INFINITY outside the
 * grid, so such lanes never hit). */
SCL_INLINE RayPacket scl_camera_rays(const float* m, const LensParams* lens, uint tx, uint ty, uint sw, uint sh,
                                     float inv_s, float max_range, float* dx, float* dy, float* dz, float* tmax) {
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint su = tx + (uint)(l % SCL_TILE_W), sv = ty + (uint)(l / SCL_TILE_W);
    const float px = ((float)min(su, sw - 1) + 0.5f) * inv_s;
    const float py = ((float)min(sv, sh - 1) + 0.5f) * inv_s;
    const LensDir d = scl_lens_direction(lens, px, py);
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
SCL_INLINE RayPacket scl_camera_rays_timed(const PoseWindow* pose, const LensParams* lens, uint tx, uint ty, uint sw,
                                           uint sh, float inv_s, float max_range, const float* f, float* ox,
                                           float* oy, float* oz, float* dx, float* dy, float* dz, float* tmax) {
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint su = tx + (uint)(l % SCL_TILE_W), sv = ty + (uint)(l / SCL_TILE_W);
    const float px = ((float)min(su, sw - 1) + 0.5f) * inv_s;
    const float py = ((float)min(sv, sh - 1) + 0.5f) * inv_s;
    const LensDir d = scl_lens_direction(lens, px, py);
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
