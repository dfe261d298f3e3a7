/* Depth camera: one ray per pixel through its lens (lens.h), range to the
 * first surface. Each work-item traces one SCL_TILE_W x SCL_TILE_H tile as a
 * packet. range[v * width + u] = distance in metres, +INFINITY beyond
 * max_range. */
#include "raycast.h"
#include "sensor_types.h"
#include "camera_rays.h"

/* Parameters by value: no buffer write (and no host wait) per frame. */
kernel void depth_camera(DepthCameraLaunch params, global float* range, SCL_SCENE_PARAMS) {
  const DepthCameraLaunch* p = &params;
  const uint w = p->lens.width, hgt = p->lens.height;
  const uint tiles_x = (w + SCL_TILE_W - 1) / SCL_TILE_W;
  const uint tile = (uint)get_global_id(0);
  const uint tx = (tile % tiles_x) * SCL_TILE_W, ty = (tile / tiles_x) * SCL_TILE_H;
  if (ty >= hgt) return;

  float dx[SCL_PACKET], dy[SCL_PACKET], dz[SCL_PACKET], t1[SCL_PACKET];
  const RayPacket r = scl_camera_rays(p->sensor_to_world, &p->lens, 0, tx, ty, w, hgt, 1.0f, p->max_range, dx, dy, dz,
                                      t1);
  HitPacket h = scl_no_hit(SCL_LOADN(t1));
  const SceneView s = SCL_SCENE_VIEW();
  scl_trace(&s, &r, &h, 0);

  float t[SCL_PACKET];
  int tri[SCL_PACKET];
  SCL_STOREN(h.t, t);
  SCL_STOREN(h.tri, tri);
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint u = tx + (uint)(l % SCL_TILE_W), v = ty + (uint)(l / SCL_TILE_W);
    if (u < w && v < hgt) range[v * w + u] = tri[l] >= 0 ? t[l] : INFINITY;
  }
}
