/* Ray traversal of the two-level scene, written once over a packet width.
 *
 * SCL_PACKET rays travel together through the BVH in one work-item, every
 * operation on `realN` (floatN) acting on all of them: PoCL does not vectorise
 * divergent work-items, so on CPUs SIMD must be explicit (SCL_PACKET 16 maps
 * to one AVX-512 register). On GPUs SCL_PACKET 1 gives one ray per work-item
 * from the same code. Device code only: include after scene_types.h. */
#ifndef SENSORCL_KERNELS_RAYCAST_H
#define SENSORCL_KERNELS_RAYCAST_H
#include "scene_types.h"

/* Watertightness relies on exact negation of shared-edge terms: no FMA fusion. */
#pragma OPENCL FP_CONTRACT OFF

#ifndef SCL_PACKET
#define SCL_PACKET 1
#endif

#define SCL_CAT_(a, b) a##b
#define SCL_CAT(a, b) SCL_CAT_(a, b)
#if SCL_PACKET == 1
typedef float realN;
typedef int intN;
#define SCL_ANY(m) (m)
#define SCL_LANE0(v) (v)
#define SCL_LOADN(p) ((p)[0])
#define SCL_STOREN(v, p) ((p)[0] = (v))
#else
typedef SCL_CAT(float, SCL_PACKET) realN;
typedef SCL_CAT(int, SCL_PACKET) intN;
/* PoCL's any() on int16 is a chain of shuffles and branches; a reduction
 * compiles to one mask test (kortest) on AVX-512. */
#if defined(__clang__) && __has_builtin(__builtin_reduce_or)
#define SCL_ANY(m) (__builtin_reduce_or(m) != 0)
#else
#define SCL_ANY(m) any(m)
#endif
#define SCL_LANE0(v) ((v).s0)
#define SCL_LOADN(p) SCL_CAT(vload, SCL_PACKET)(0, (p))
#define SCL_STOREN(v, p) SCL_CAT(vstore, SCL_PACKET)((v), 0, (p))
#endif

/* Image tile traced as one packet: SCL_TILE_W x SCL_TILE_H pixels. */
#if SCL_PACKET == 16
#define SCL_TILE_W 4
#define SCL_TILE_H 4
#elif SCL_PACKET == 8
#define SCL_TILE_W 4
#define SCL_TILE_H 2
#elif SCL_PACKET == 4
#define SCL_TILE_W 2
#define SCL_TILE_H 2
#else
#define SCL_TILE_W SCL_PACKET
#define SCL_TILE_H 1
#endif

#define SCL_STACK 96
/* PoCL does not inline the traversal helpers on its own; calls would spill
 * the packet to memory at every triangle. */
#define SCL_INLINE inline __attribute__((always_inline))
/* Robust slab test (Ize 2013): widen the exit distance by 2 gamma(3) so that
 * rounding never culls a box that the ray grazes. */
#define SCL_BOX_SLACK 1.0000008f

#include "pose.h"

/* The scene as kernels see it; built from SCL_SCENE_PARAMS by scl_scene(). */
typedef struct SceneView {
  global const BvhNode* top;
  uint top_count;
  global const DeviceInstance* instances;
  global const BvhNode* nodes;
  global const Triangle* tris;
  global const uint* tri_ids;
  global const uint* tri_materials;
  global const DeviceMaterial* materials;
  global const PoseWindow* motions;
  /* Read at shade time only (kernels/surface.h), never during traversal. */
  global const DeviceInstanceShading* shading; /* per slot */
  global const TriangleColors* tri_colors;
  global const TriangleUvs* tri_uvs;
  global const TriangleNormals* tri_normals;
  global const DeviceTexture* textures;
  global const float* texels;
} SceneView;

#define SCL_SCENE_PARAMS                                                                \
  global const BvhNode *scene_top, uint scene_top_count,                               \
      global const DeviceInstance *scene_instances, global const BvhNode *scene_nodes, \
      global const Triangle *scene_tris, global const uint *scene_tri_ids,                  \
      global const uint *scene_tri_materials, global const DeviceMaterial *scene_materials,  \
      global const PoseWindow *scene_motions, global const DeviceInstanceShading *scene_shading, \
      global const TriangleColors *scene_tri_colors, global const TriangleUvs *scene_tri_uvs,      \
      global const TriangleNormals *scene_tri_normals, global const DeviceTexture *scene_textures,  \
      global const float *scene_texels
#define SCL_SCENE_VIEW()                                                                       \
  ((SceneView){scene_top, scene_top_count, scene_instances, scene_nodes, scene_tris, scene_tri_ids, \
               scene_tri_materials, scene_materials, scene_motions, scene_shading, scene_tri_colors,     \
               scene_tri_uvs, scene_tri_normals, scene_textures, scene_texels})

typedef struct RayPacket {
  realN ox, oy, oz, dx, dy, dz;
  realN tmin;
} RayPacket;

/* Closest hit so far per lane: t (the lane's current tmax), barycentrics,
 * triangle (global BVH-order index, -1: none) and instance slot. */
typedef struct HitPacket {
  realN t, u, v;
  intN tri, slot;
} HitPacket;

/* Reciprocal direction with zero components nudged off zero, so slab
 * distances stay finite (no 0 * inf NaN). */
SCL_INLINE realN scl_safe_rcp(realN d) {
  const realN tiny = (realN)(1e-20f);
  return (realN)(1.0f) / select(d, copysign(tiny, d), fabs(d) < tiny);
}

/* Slab test with origin pre-scaled (oi = o * inv_dir) so each slab costs one
 * fused multiply-add. Its rounding error (about an ulp of the origin) is
 * covered by the host padding every box (scene/bvh.cpp). */
SCL_INLINE intN scl_hit_box(global const BvhNode* n, const RayPacket* r, realN ix, realN iy, realN iz,
                            realN oix, realN oiy, realN oiz, realN tmax) {
  const realN x0 = fma((realN)(n->lo[0]), ix, -oix), x1 = fma((realN)(n->hi[0]), ix, -oix);
  const realN y0 = fma((realN)(n->lo[1]), iy, -oiy), y1 = fma((realN)(n->hi[1]), iy, -oiy);
  const realN z0 = fma((realN)(n->lo[2]), iz, -oiz), z1 = fma((realN)(n->hi[2]), iz, -oiz);
  const realN tn = max(max(min(x0, x1), min(y0, y1)), max(min(z0, z1), r->tmin));
  const realN tf = min(min(max(x0, x1), max(y0, y1)), min(max(z0, z1), tmax));
  return tn <= tf * SCL_BOX_SLACK;
}

/* Edge function of the edge (p, q) seen from the ray: the triple product
 * d . (p x q) of origin-relative vertices. The neighbour triangle evaluates
 * the same edge as (q, p), which is the exact negation, so a ray through a
 * shared edge can never slip between two triangles. */
SCL_INLINE realN scl_edge(const RayPacket* r, realN px, realN py, realN pz, realN qx, realN qy,
                      realN qz) {
  return r->dx * (py * qz - pz * qy) + r->dy * (pz * qx - px * qz) + r->dz * (px * qy - py * qx);
}

/* The distance test runs on the numerator and |det| (no division) so that
 * the common miss costs no vdivps; only packets with a hit divide. */
SCL_INLINE void scl_intersect_triangle(global const Triangle* tri, int index, int slot,
                                       const RayPacket* r, HitPacket* h) {
  const realN ax = tri->v0[0] - r->ox, ay = tri->v0[1] - r->oy, az = tri->v0[2] - r->oz;
  const realN bx = tri->v1[0] - r->ox, by = tri->v1[1] - r->oy, bz = tri->v1[2] - r->oz;
  const realN cx = tri->v2[0] - r->ox, cy = tri->v2[1] - r->oy, cz = tri->v2[2] - r->oz;
  const realN e_ab = scl_edge(r, ax, ay, az, bx, by, bz);
  const realN e_bc = scl_edge(r, bx, by, bz, cx, cy, cz);
  const realN e_ca = scl_edge(r, cx, cy, cz, ax, ay, az);
  const realN lo = min(min(e_ab, e_bc), e_ca), hi = max(max(e_ab, e_bc), e_ca);
  const realN det = r->dx * tri->n[0] + r->dy * tri->n[1] + r->dz * tri->n[2];
  const realN num = ax * tri->n[0] + ay * tri->n[1] + az * tri->n[2];
  const realN sum = e_ab + e_bc + e_ca;
  const realN adet = fabs(det), snum = select(num, -num, det < 0.0f); /* t = snum / adet */
  const intN ok = ((lo >= 0.0f) | (hi <= 0.0f)) & (det != 0.0f) & (sum != 0.0f) &
                  (snum > r->tmin * adet) & (snum < h->t * adet);
  if (!SCL_ANY(ok)) return;
  const realN t = num / det;
  const intN take = ok & (t > r->tmin) & (t < h->t);  /* exact recheck after rounding */
  const realN inv = (realN)(1.0f) / sum;
  h->t = select(h->t, t, take);
  h->u = select(h->u, e_ca * inv, take);
  h->v = select(h->v, e_ab * inv, take);
  h->tri = select(h->tri, (intN)(index), take);
  h->slot = select(h->slot, (intN)(slot), take);
}

/* Internal node: pushes the far child, returns the near one, ordered by the
 * sign of lane 0's direction on the node's split axis. */
SCL_INLINE int scl_descend(global const BvhNode* n, const RayPacket* r, int* stack, int* sp) {
  const int axis = -n->count;
  const realN d = axis == 0 ? r->dx : (axis == 1 ? r->dy : r->dz);
  const int far = SCL_LANE0(d) < 0.0f ? 0 : 1;
  stack[(*sp)++] = n->first + far;
  return n->first + (1 - far);
}

/* Lanes that hit nothing yet and may still hit: for any-hit queries a found
 * hit sets t to -INFINITY, which fails every later box test. */
SCL_INLINE void scl_traverse_mesh(const SceneView* s, global const DeviceInstance* inst, int slot,
                              const RayPacket* r, HitPacket* h, int any_hit) {
  const realN ix = scl_safe_rcp(r->dx), iy = scl_safe_rcp(r->dy), iz = scl_safe_rcp(r->dz);
  const realN oix = r->ox * ix, oiy = r->oy * iy, oiz = r->oz * iz;
  int stack[SCL_STACK];
  int sp = 0;
  int node = (int)inst->root;
  const int tri_base = (int)inst->triangle_base;
  for (;;) {
    global const BvhNode* n = s->nodes + node;
    if (SCL_ANY(scl_hit_box(n, r, ix, iy, iz, oix, oiy, oiz, h->t))) {
      if (n->count > 0) {
        const int first = tri_base + n->first;
        for (int i = 0; i < n->count; ++i) scl_intersect_triangle(s->tris + first + i, first + i, slot, r, h);
        if (any_hit) {
          h->t = select(h->t, (realN)(-INFINITY), h->tri >= 0);
          if (!SCL_ANY(h->t >= r->tmin)) return;
        }
      } else {
        node = scl_descend(n, r, stack, &sp);
        continue;
      }
    }
    if (sp == 0) return;
    node = stack[--sp];
  }
}

SCL_INLINE RayPacket scl_to_object(const RayPacket* r, global const float* m) {
  RayPacket o;
  o.ox = m[0] * r->ox + m[1] * r->oy + m[2] * r->oz + m[3];
  o.oy = m[4] * r->ox + m[5] * r->oy + m[6] * r->oz + m[7];
  o.oz = m[8] * r->ox + m[9] * r->oy + m[10] * r->oz + m[11];
  o.dx = m[0] * r->dx + m[1] * r->dy + m[2] * r->dz;
  o.dy = m[4] * r->dx + m[5] * r->dy + m[6] * r->dz;
  o.dz = m[8] * r->dx + m[9] * r->dy + m[10] * r->dz;
  o.tmin = r->tmin;
  return o;
}

/* The packet in the object space of a moving rigid instance, each lane at
 * its own fraction f of the window. */
SCL_INLINE RayPacket scl_to_object_moving(const RayPacket* r, global const PoseWindow* m, realN f) {
  const PoseAtN p = scl_pose_atN(*m, f);
  RayPacket o;
  o.ox = r->ox - p.px, o.oy = r->oy - p.py, o.oz = r->oz - p.pz;
  o.dx = r->dx, o.dy = r->dy, o.dz = r->dz;
  scl_rotateN(-p.qx, -p.qy, -p.qz, p.qw, &o.ox, &o.oy, &o.oz);
  scl_rotateN(-p.qx, -p.qy, -p.qz, p.qw, &o.dx, &o.dy, &o.dz);
  o.tmin = r->tmin;
  return o;
}

/* Traces a packet through the top level and the meshes of the instances it
 * meets. The direction is not renormalised in object space, so t is the same
 * in both spaces for any affine instance transform. With `timed`, the lanes
 * are fired at fractions f of the window and moving instances (motion top
 * levels) are met at their pose of that moment. */
SCL_INLINE void scl_trace_at(const SceneView* s, const RayPacket* r, HitPacket* h, int any_hit, int timed,
                             realN f) {
  if (s->top_count == 0) return;
  const realN ix = scl_safe_rcp(r->dx), iy = scl_safe_rcp(r->dy), iz = scl_safe_rcp(r->dz);
  const realN oix = r->ox * ix, oiy = r->oy * iy, oiz = r->oz * iz;
  int stack[SCL_STACK];
  int sp = 0;
  int node = 0;
  for (;;) {
    global const BvhNode* n = s->top + node;
    if (SCL_ANY(scl_hit_box(n, r, ix, iy, iz, oix, oiy, oiz, h->t))) {
      if (n->count > 0) {
        for (int i = 0; i < n->count; ++i) {
          global const DeviceInstance* inst = s->instances + n->first + i;
          const RayPacket obj = timed && inst->motion != SCL_NO_HIT
                                    ? scl_to_object_moving(r, s->motions + inst->motion, f)
                                    : scl_to_object(r, inst->world_to_object);
          scl_traverse_mesh(s, inst, n->first + i, &obj, h, any_hit);
        }
        if (any_hit && !SCL_ANY(h->t >= r->tmin)) return;
      } else {
        node = scl_descend(n, r, stack, &sp);
        continue;
      }
    }
    if (sp == 0) return;
    node = stack[--sp];
  }
}

SCL_INLINE void scl_trace(const SceneView* s, const RayPacket* r, HitPacket* h, int any_hit) {
  scl_trace_at(s, r, h, any_hit, 0, (realN)(0.0f));
}

inline HitPacket scl_no_hit(realN tmax) {
  HitPacket h;
  h.t = tmax;
  h.u = (realN)(0.0f);
  h.v = (realN)(0.0f);
  h.tri = (intN)(-1);
  h.slot = (intN)(-1);
  return h;
}

/* Material of a hit triangle (global BVH-order index). */
SCL_INLINE DeviceMaterial scl_material(const SceneView* s, int tri) {
  return s->materials[s->tri_materials[tri]];
}

/* An object-space normal n of slot's instance turned to world space (not
 * normalised): n_w = W^T n with W the world-to-object map for a static
 * instance (right for any affine map), or rotated by the pose at fraction f
 * of the window for a moving one when the ray is timed. */
SCL_INLINE void scl_normal_to_world(const SceneView* s, int slot, int timed, float f, float nx, float ny, float nz,
                                    float* out) {
  global const DeviceInstance* inst = s->instances + slot;
  if (timed && inst->motion != SCL_NO_HIT) {
    const PoseAt1 p = scl_pose_at1(s->motions[inst->motion], f);
    out[0] = nx, out[1] = ny, out[2] = nz;
    scl_rotate1(p.qx, p.qy, p.qz, p.qw, &out[0], &out[1], &out[2]);
    return;
  }
  global const float* w = inst->world_to_object;
  out[0] = w[0] * nx + w[4] * ny + w[8] * nz;
  out[1] = w[1] * nx + w[5] * ny + w[9] * nz;
  out[2] = w[2] * nx + w[6] * ny + w[10] * nz;
}

/* Unit world normal at a hit on triangle tri (global BVH order) of a ray
 * (dx, dy, dz) fired at fraction f of the window (timed): of the object-space
 * normal `shading` (null: the face normal), on the side of the face normal
 * that faces the ray. */
SCL_INLINE void scl_hit_normal(const SceneView* s, int tri, int slot, const float* shading, float dx, float dy,
                               float dz, int timed, float f, float* out) {
  global const float* fn = s->tris[tri].n;
  float face[3], n[3];
  scl_normal_to_world(s, slot, timed, f, fn[0], fn[1], fn[2], face);
  if (shading) scl_normal_to_world(s, slot, timed, f, shading[0], shading[1], shading[2], n);
  else n[0] = face[0], n[1] = face[1], n[2] = face[2];
  const float len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  const float sgn = (face[0] * dx + face[1] * dy + face[2] * dz) > 0.0f ? -1.0f : 1.0f;
  const float inv = len > 0.0f ? sgn / len : 0.0f;
  out[0] = n[0] * inv;
  out[1] = n[1] * inv;
  out[2] = n[2] * inv;
}

/* Unit geometric normal of a hit at the window's start, facing the ray. */
SCL_INLINE void scl_world_normal(const SceneView* s, int tri, int slot, float dx, float dy, float dz, float* out) {
  scl_hit_normal(s, tri, slot, 0, dx, dy, dz, 0, 0.0f, out);
}

#endif
