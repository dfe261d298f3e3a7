/* Ray-cast kernels over a buffer of rays: closest hit and any hit (shadow /
 * occlusion). Each work-item takes SCL_PACKET consecutive rays; callers order
 * rays so that neighbours are coherent (camera tiles, lidar beams). */
#include "raycast.h"

/* Gathers SCL_PACKET rays from the AoS buffer; lanes past the end repeat the
 * last ray with an empty interval so they never hit. */
inline RayPacket load_packet(global const Ray* rays, uint count, uint base) {
  float ox[SCL_PACKET], oy[SCL_PACKET], oz[SCL_PACKET], dx[SCL_PACKET], dy[SCL_PACKET],
      dz[SCL_PACKET], t0[SCL_PACKET];
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint i = min(base + (uint)l, count - 1);
    global const Ray* r = rays + i;
    ox[l] = r->org[0];
    oy[l] = r->org[1];
    oz[l] = r->org[2];
    dx[l] = r->dir[0];
    dy[l] = r->dir[1];
    dz[l] = r->dir[2];
    t0[l] = r->tmin;
  }
  RayPacket p;
  p.ox = SCL_LOADN(ox);
  p.oy = SCL_LOADN(oy);
  p.oz = SCL_LOADN(oz);
  p.dx = SCL_LOADN(dx);
  p.dy = SCL_LOADN(dy);
  p.dz = SCL_LOADN(dz);
  p.tmin = SCL_LOADN(t0);
  return p;
}

inline realN load_tmax(global const Ray* rays, uint count, uint base) {
  float t1[SCL_PACKET];
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint i = base + (uint)l;
    t1[l] = i < count ? rays[i].tmax : -INFINITY;
  }
  return SCL_LOADN(t1);
}

kernel void cast_rays(global const Ray* rays, uint count, global Hit* hits, SCL_SCENE_PARAMS) {
  const uint base = (uint)get_global_id(0) * SCL_PACKET;
  if (base >= count) return;
  const SceneView s = SCL_SCENE_VIEW();
  const RayPacket r = load_packet(rays, count, base);
  HitPacket h = scl_no_hit(load_tmax(rays, count, base));
  scl_trace(&s, &r, &h, 0);

  float t[SCL_PACKET], u[SCL_PACKET], v[SCL_PACKET];
  int tri[SCL_PACKET], slot[SCL_PACKET];
  SCL_STOREN(h.t, t);
  SCL_STOREN(h.u, u);
  SCL_STOREN(h.v, v);
  SCL_STOREN(h.tri, tri);
  SCL_STOREN(h.slot, slot);
  for (int l = 0; l < SCL_PACKET && base + (uint)l < count; ++l) {
    global Hit* out = hits + base + l;
    if (tri[l] < 0) {
      out->t = INFINITY;
      out->u = out->v = 0.0f;
      out->instance = out->triangle = SCL_NO_HIT;
      out->normal[0] = out->normal[1] = out->normal[2] = 0.0f;
      continue;
    }
    global const Ray* ray = rays + base + l;
    out->t = t[l];
    out->u = u[l];
    out->v = v[l];
    out->instance = s.instances[slot[l]].instance;
    out->triangle = s.tri_ids[tri[l]];
    float n[3];
    scl_world_normal(&s, tri[l], slot[l], ray->dir[0], ray->dir[1], ray->dir[2], n);
    out->normal[0] = n[0];
    out->normal[1] = n[1];
    out->normal[2] = n[2];
  }
}

/* occluded[i] = 1 when anything lies strictly inside (tmin, tmax) of ray i. */
kernel void occluded_rays(global const Ray* rays, uint count, global int* occluded,
                          SCL_SCENE_PARAMS) {
  const uint base = (uint)get_global_id(0) * SCL_PACKET;
  if (base >= count) return;
  const SceneView s = SCL_SCENE_VIEW();
  const RayPacket r = load_packet(rays, count, base);
  HitPacket h = scl_no_hit(load_tmax(rays, count, base));
  scl_trace(&s, &r, &h, 1);
  int tri[SCL_PACKET];
  SCL_STOREN(h.tri, tri);
  for (int l = 0; l < SCL_PACKET && base + (uint)l < count; ++l) occluded[base + l] = tri[l] >= 0;
}
