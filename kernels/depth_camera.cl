/* Depth camera: one pinhole ray per pixel, range to the first surface.
 * Each work-item traces one SCL_TILE_W x SCL_TILE_H tile as a packet.
 * range[v * width + u] = distance in metres, +INFINITY beyond max_range. */
#include "raycast.h"
#include "sensor_types.h"

/* Parameters by value: no buffer write (and no host wait) per frame. */
kernel void depth_camera(PinholeParams params, global float* range, SCL_SCENE_PARAMS) {
  const PinholeParams* p = &params;
  const uint tiles_x = (p->width + SCL_TILE_W - 1) / SCL_TILE_W;
  const uint tile = (uint)get_global_id(0);
  const uint tx = (tile % tiles_x) * SCL_TILE_W, ty = (tile / tiles_x) * SCL_TILE_H;
  if (ty >= p->height) return;
  const float* m = p->sensor_to_world;

  float dx[SCL_PACKET], dy[SCL_PACKET], dz[SCL_PACKET], t1[SCL_PACKET];
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint u = tx + (uint)(l % SCL_TILE_W), v = ty + (uint)(l / SCL_TILE_W);
    const float a = -((float)min(u, p->width - 1) + 0.5f - p->cx) / p->fx;
    const float b = -((float)min(v, p->height - 1) + 0.5f - p->cy) / p->fy;
    const float inv = rsqrt(1.0f + a * a + b * b);
    dx[l] = (m[0] + m[1] * a + m[2] * b) * inv;
    dy[l] = (m[4] + m[5] * a + m[6] * b) * inv;
    dz[l] = (m[8] + m[9] * a + m[10] * b) * inv;
    t1[l] = (u < p->width && v < p->height) ? p->max_range : -INFINITY;
  }
  RayPacket r;
  r.ox = (realN)(m[3]);
  r.oy = (realN)(m[7]);
  r.oz = (realN)(m[11]);
  r.dx = SCL_LOADN(dx);
  r.dy = SCL_LOADN(dy);
  r.dz = SCL_LOADN(dz);
  r.tmin = (realN)(0.0f);
  HitPacket h = scl_no_hit(SCL_LOADN(t1));
  const SceneView s = SCL_SCENE_VIEW();
  scl_trace(&s, &r, &h, 0);

  float t[SCL_PACKET];
  int tri[SCL_PACKET];
  SCL_STOREN(h.t, t);
  SCL_STOREN(h.tri, tri);
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint u = tx + (uint)(l % SCL_TILE_W), v = ty + (uint)(l / SCL_TILE_W);
    if (u < p->width && v < p->height) range[v * p->width + u] = tri[l] >= 0 ? t[l] : INFINITY;
  }
}
