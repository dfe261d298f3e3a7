/* Shaded camera (sensors/camera.hpp): one ray per sample of the
 * (s width) x (s height) sample image, traced SCL_TILE_W x SCL_TILE_H samples
 * per work-item as a packet; one any-hit shadow packet per light.
 *
 * Sample (su, sv) is at the continuous OUTPUT-image point
 * ((su + 0.5) / s, (sv + 0.5) / s), i.e. s x s positions inside each pixel;
 * its ray is scl_lens_direction (lens.h) of that point, rotated to the world
 * by the frame-start pose - or, over an exposure (timed), by the pose of the
 * sample's moment, at which moving instances and shadow rays meet it too.
 *
 * Radiance (linear, no 1/pi): a hit with albedo a (material x vertex colour
 * x texture, kernels/surface.h) and unit normal n (kernels/surface.h: the
 * interpolated vertex normals where the mesh has them, else the face normal;
 * facing the ray; also the `normal` output) reads
 *   L = a * (sum_lights E_i * max(0, n . l_i) * visible_i + ambient)
 * with E_i the light's irradiance (directional) or I / d^2 (point); a miss
 * reads sky. In fog (the scene's Atmosphere) a sample at distance d reads
 * L e^(-alpha d) + fog_rgb (1 - e^(-alpha d)) (Koschmieder), a miss fog_rgb.
 *
 * Outputs: color[(sv * s w + su) * 3 + c]: the sample image (BoxDownsample(s)
 * on the host side reduces it). depth / normal / instance / class: OUTPUT
 * size, from the sample (s/2, s/2) of each pixel (the centre for odd s).
 * Each only where SCL_CAMERA_OUTPUTS has its bit (below). */
#include "raycast.h"
#include "camera_types.h"
#include "philox.h"
#include "camera_rays.h"
#include "surface.h"

/* The supersampling factor s: SCL_CAMERA_SUPERSAMPLE where the program is
 * built for one (Camera builds one per factor), so every division and
 * remainder by s below is by a constant (at s = 1, none is left; as
 * run-time divisions they cost a 1280x720 frame 3-5 %); else the
 * parameter's. Both come from the same CameraParams. */
#ifdef SCL_CAMERA_SUPERSAMPLE
#define SCL_CAMERA_S(p) ((uint)(SCL_CAMERA_SUPERSAMPLE))
#else
#define SCL_CAMERA_S(p) ((p)->supersample)
#endif

/* The channels this build writes (SCL_CAMERA_OUT_* bits, camera_types.h);
 * the other outputs' buffers may be null. Without colour the kernel casts
 * no shadow rays and reads no albedo; with neither colour nor normal it
 * computes no normals. Writing all five channels is 36 bytes a pixel:
 * colour alone takes about 13 % less kernel time at 1280x720. */
#ifndef SCL_CAMERA_OUTPUTS
#define SCL_CAMERA_OUTPUTS SCL_CAMERA_OUT_ALL
#endif
#define SCL_CAMERA_WRITES(bits) ((SCL_CAMERA_OUTPUTS & (bits)) != 0)

/* The sensor-frame lens direction of every sample of the (s width) x
 * (s height) grid, 3 floats each: a camera's parameters are fixed, so it
 * fills this once per device and `camera` reads it instead of evaluating
 * the lens for every sample of every frame. */
kernel void camera_lens_table(CameraKernelParams params, global float* table) {
  const uint s = SCL_CAMERA_S(&params), sw = params.width * s, sh = params.height * s;
  const size_t i = get_global_id(0);
  if (i >= (size_t)sw * sh) return;
  const LensDir d = scl_camera_lens_dir(&params.lens, 0, (uint)(i % sw), (uint)(i / sw), sw, 1.0f / (float)s);
  table[3 * i] = d.x, table[3 * i + 1] = d.y, table[3 * i + 2] = d.z;
}

/* lens_table: camera_lens_table's, or 0 (the lens is then evaluated per sample). */
kernel void camera(CameraKernelParams params, global float* color, global float* depth, global float* normal,
                   global float* instance, global float* class_id, global const float* lens_table,
                   SCL_SCENE_PARAMS) {
  const CameraKernelParams* p = &params;
  const uint s = SCL_CAMERA_S(p);
  const uint sw = p->width * s, sh = p->height * s;
  const uint tiles_x = (sw + SCL_TILE_W - 1) / SCL_TILE_W;
  const uint tile = (uint)get_global_id(0);
  const uint tx = (tile % tiles_x) * SCL_TILE_W, ty = (tile / tiles_x) * SCL_TILE_H;
  if (ty >= sh) return;
  const float* m = p->sensor_to_world;
  const float inv_s = 1.0f / (float)s;

  float dx[SCL_PACKET], dy[SCL_PACKET], dz[SCL_PACKET], t1[SCL_PACKET];
  float ox[SCL_PACKET], oy[SCL_PACKET], oz[SCL_PACKET], when[SCL_PACKET];
  const int timed = p->timed != 0;
  RayPacket r;
  if (timed) {
    /* Sub-sample (i, j) = (sv % s, su % s) of a pixel fires in stratum
     * k = s ((i + j) % s) + j of its s^2: every sub-column and every sub-row
     * spans the whole exposure. The pixel's strata are rotated by r, drawn
     * per pixel (Cranley-Patterson): f = frac((k + 1/2) / s^2 + r), so each
     * sample's time is uniform over the exposure (no bias) and the pixel's
     * s^2 times stay stratified (low variance). */
    const SclKey key = scl_philox_key(((ulong)p->stream_hi << 32) | p->stream_lo);
    const ulong frame = ((ulong)p->frame_hi << 32) | p->frame_lo;
    const float inv_n = 1.0f / (float)(s * s);
    for (int l = 0; l < SCL_PACKET; ++l) {
      const uint su = min(tx + (uint)(l % SCL_TILE_W), sw - 1), sv = min(ty + (uint)(l / SCL_TILE_W), sh - 1);
      const uint i = sv % s, j = su % s, k = s * ((i + j) % s) + j;
      const uint pixel = (sv / s) * p->width + su / s;
      const SclU32x4 x = scl_philox4x32_10(scl_philox_counter(frame, pixel, SCL_CAMERA_SHUTTER_DRAW), key);
      const float f = ((float)k + 0.5f) * inv_n + scl_u32_to_unit_float(x.v[0]);
      when[l] = f >= 1.0f ? f - 1.0f : f;
    }
    r = scl_camera_rays_timed(&p->pose, &p->lens, lens_table, tx, ty, sw, sh, inv_s, p->max_range, when, ox, oy, oz,
                              dx, dy, dz, t1);
  } else {
    r = scl_camera_rays(m, &p->lens, lens_table, tx, ty, sw, sh, inv_s, p->max_range, dx, dy, dz, t1);
    for (int l = 0; l < SCL_PACKET; ++l) ox[l] = m[3], oy[l] = m[7], oz[l] = m[11], when[l] = 0.0f;
  }
  HitPacket h = scl_no_hit(SCL_LOADN(t1));
  const SceneView sc = SCL_SCENE_VIEW();
  scl_trace_at(&sc, &r, &h, 0, timed, SCL_LOADN(when));

  float t[SCL_PACKET], bu[SCL_PACKET], bv[SCL_PACKET];
  int tri[SCL_PACKET], slot[SCL_PACKET];
  SCL_STOREN(h.t, t);
  SCL_STOREN(h.u, bu);
  SCL_STOREN(h.v, bv);
  SCL_STOREN(h.tri, tri);
  SCL_STOREN(h.slot, slot);

  /* Hit points, normals, albedo, accumulated irradiance. */
  float hx[SCL_PACKET], hy[SCL_PACKET], hz[SCL_PACKET];
  float nx[SCL_PACKET], ny[SCL_PACKET], nz[SCL_PACKET];
  float ar[SCL_PACKET], ag[SCL_PACKET], ab[SCL_PACKET];
  float er[SCL_PACKET], eg[SCL_PACKET], eb[SCL_PACKET];
  int any_hit = 0;
  for (int l = 0; l < SCL_PACKET; ++l) {
    er[l] = p->ambient[0];
    eg[l] = p->ambient[1];
    eb[l] = p->ambient[2];
    if (tri[l] >= 0) {
      any_hit = 1;
      hx[l] = ox[l] + dx[l] * t[l];
      hy[l] = oy[l] + dy[l] * t[l];
      hz[l] = oz[l] + dz[l] * t[l];
      nx[l] = ny[l] = 0.0f, nz[l] = 1.0f;
      if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_COLOR | SCL_CAMERA_OUT_NORMAL)) {
        float n[3];
        scl_surface_normal(&sc, tri[l], slot[l], bu[l], bv[l], dx[l], dy[l], dz[l], timed, when[l], n);
        nx[l] = n[0], ny[l] = n[1], nz[l] = n[2];
      }
      ar[l] = ag[l] = ab[l] = 0.0f;
      if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_COLOR)) {
        float a[3];
        scl_surface_albedo(&sc, tri[l], slot[l], bu[l], bv[l], a);
        ar[l] = a[0], ag[l] = a[1], ab[l] = a[2];
      }
    } else {
      hx[l] = hy[l] = hz[l] = 0.0f;
      nx[l] = ny[l] = 0.0f, nz[l] = 1.0f;
      ar[l] = ag[l] = ab[l] = 0.0f;
    }
  }

  if (any_hit && SCL_CAMERA_WRITES(SCL_CAMERA_OUT_COLOR)) {
    for (uint li = 0; li < p->light_count && li < SCL_CAMERA_MAX_LIGHTS; ++li) {
      const CameraLight* L = &p->lights[li];
      float ox[SCL_PACKET], oy[SCL_PACKET], oz[SCL_PACKET];
      float lx[SCL_PACKET], ly[SCL_PACKET], lz[SCL_PACKET], lt[SCL_PACKET], w[SCL_PACKET];
      int active = 0;
      for (int l = 0; l < SCL_PACKET; ++l) {
        float vx, vy, vz, dist, e_scale;
        if (L->type == SCL_LIGHT_POINT) {
          vx = L->v[0] - hx[l], vy = L->v[1] - hy[l], vz = L->v[2] - hz[l];
          const float d2 = vx * vx + vy * vy + vz * vz;
          dist = sqrt(d2);
          const float inv = dist > 0.0f ? 1.0f / dist : 0.0f;
          vx *= inv, vy *= inv, vz *= inv;
          e_scale = d2 > 0.0f ? 1.0f / d2 : 0.0f;
        } else {
          vx = -L->v[0], vy = -L->v[1], vz = -L->v[2];
          dist = INFINITY;
          e_scale = 1.0f;
        }
        const float c = nx[l] * vx + ny[l] * vy + nz[l] * vz;
        const float eps = p->shadow_eps * (1.0f + t[l]);
        ox[l] = hx[l] + nx[l] * eps;
        oy[l] = hy[l] + ny[l] * eps;
        oz[l] = hz[l] + nz[l] * eps;
        lx[l] = vx, ly[l] = vy, lz[l] = vz;
        w[l] = c * e_scale;
        const int lit = tri[l] >= 0 && c > 0.0f && e_scale > 0.0f;
        /* Point light: stop short of it (the shadow ray must not see past). */
        lt[l] = lit ? (L->type == SCL_LIGHT_POINT ? dist - eps : 1e30f) : -INFINITY;
        if (lit) active = 1;
      }
      if (!active) continue;
      RayPacket sr;
      sr.ox = SCL_LOADN(ox);
      sr.oy = SCL_LOADN(oy);
      sr.oz = SCL_LOADN(oz);
      sr.dx = SCL_LOADN(lx);
      sr.dy = SCL_LOADN(ly);
      sr.dz = SCL_LOADN(lz);
      sr.tmin = (realN)(0.0f);
      HitPacket sh_hit = scl_no_hit(SCL_LOADN(lt));
      scl_trace_at(&sc, &sr, &sh_hit, 1, timed, SCL_LOADN(when));
      float st[SCL_PACKET];
      int stri[SCL_PACKET];
      SCL_STOREN(sh_hit.t, st);
      SCL_STOREN(sh_hit.tri, stri);
      for (int l = 0; l < SCL_PACKET; ++l) {
        if (lt[l] >= 0.0f && stri[l] < 0) {
          er[l] += L->rgb[0] * w[l];
          eg[l] += L->rgb[1] * w[l];
          eb[l] += L->rgb[2] * w[l];
        }
      }
    }
  }

  const uint mid = s / 2;
  for (int l = 0; l < SCL_PACKET; ++l) {
    const uint su = tx + (uint)(l % SCL_TILE_W), sv = ty + (uint)(l / SCL_TILE_W);
    if (su >= sw || sv >= sh) continue;
    const int hit = tri[l] >= 0;
    if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_COLOR)) {
      global float* c = color + ((size_t)sv * sw + su) * 3;
      c[0] = hit ? ar[l] * er[l] : p->sky[0];
      c[1] = hit ? ag[l] * eg[l] : p->sky[1];
      c[2] = hit ? ab[l] * eb[l] : p->sky[2];
      if (p->fog_extinction > 0.0f) { /* Koschmieder: transmitted colour plus airlight */
        const float transmit = hit ? exp(-p->fog_extinction * t[l]) : 0.0f;
        for (int k = 0; k < 3; ++k) c[k] = c[k] * transmit + p->fog_rgb[k] * (1.0f - transmit);
      }
    }
    if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_ALL & ~SCL_CAMERA_OUT_COLOR) && su % s == mid && sv % s == mid) {
      const size_t o = (size_t)(sv / s) * p->width + su / s;
      if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_DEPTH)) depth[o] = hit ? t[l] : INFINITY;
      if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_NORMAL)) {
        normal[o * 3 + 0] = hit ? nx[l] : 0.0f;
        normal[o * 3 + 1] = hit ? ny[l] : 0.0f;
        normal[o * 3 + 2] = hit ? nz[l] : 0.0f;
      }
      if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_INSTANCE))
        instance[o] = hit ? (float)sc.instances[slot[l]].instance : -1.0f;
      if (SCL_CAMERA_WRITES(SCL_CAMERA_OUT_CLASS)) class_id[o] = hit ? (float)sc.shading[slot[l]].class_id : -1.0f;
    }
  }
}
