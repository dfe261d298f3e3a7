/* Surface colour and normal at a hit, for shading kernels (camera.cl) and
 * the lidar's incidence angle (lidar_beams.cl). Device code only; include
 * after raycast.h. Reads only the shade-time parts of the scene (instance
 * shading records, per-triangle colours, texture coordinates and vertex
 * normals, textures), so tracing costs the same whether a scene has them or
 * not.
 *
 * Normal of a hit with barycentrics (u, v) (w = 1 - u - v):
 *   normalize(w n0 + u n1 + v n2)     if the mesh has vertex normals
 *   the face normal (v1 - v0) x (v2 - v0)    otherwise
 * in world space at the ray's moment, on the side of the face normal that
 * faces the ray (so a back-facing hit flips the vertex normals with it).
 *
 * Albedo of a hit on triangle `tri` (global BVH order) of instance slot
 * `slot` with barycentrics (u, v) of v1, v2 (w = 1 - u - v of v0):
 *   material albedo
 *   x (w c0 + u c1 + v c2)            if the mesh has per-vertex colours
 *   x texel(w t0 + u t1 + v t2)       if the material has a texture
 * with t0..t2 the corners' texture coordinates ((0, 0) if the mesh has none).
 * texel() filters bilinearly between texel centres with wrap (repeat)
 * addressing: texel (x, y) (row y from the top) has its centre at
 * u = (x + 0.5) / width, v = 1 - (y + 0.5) / height. */
#ifndef SENSORCL_KERNELS_SURFACE_H
#define SENSORCL_KERNELS_SURFACE_H

inline int scl_wrap_index(int i, int n) {
  i %= n;
  return i < 0 ? i + n : i;
}

inline void scl_texture_bilinear(global const DeviceTexture* t, global const float* texels, float u, float v,
                                 float* out) {
  if (!(isfinite(u) && isfinite(v))) u = v = 0.0f;
  const int w = (int)t->width, h = (int)t->height;
  const float x = (u - floor(u)) * (float)w - 0.5f;
  const float y = (1.0f - (v - floor(v))) * (float)h - 0.5f;
  const float x0 = floor(x), y0 = floor(y);
  const float fx = x - x0, fy = y - y0;
  const int ix0 = scl_wrap_index((int)x0, w), iy0 = scl_wrap_index((int)y0, h);
  const int ix1 = ix0 + 1 == w ? 0 : ix0 + 1, iy1 = iy0 + 1 == h ? 0 : iy0 + 1;
  global const float* r0 = texels + ((size_t)t->offset + (size_t)iy0 * (size_t)w) * 3;
  global const float* r1 = texels + ((size_t)t->offset + (size_t)iy1 * (size_t)w) * 3;
  for (int c = 0; c < 3; ++c) {
    const float top = r0[ix0 * 3 + c] + fx * (r0[ix1 * 3 + c] - r0[ix0 * 3 + c]);
    const float bottom = r1[ix0 * 3 + c] + fx * (r1[ix1 * 3 + c] - r1[ix0 * 3 + c]);
    out[c] = top + fy * (bottom - top);
  }
}

inline void scl_surface_albedo(const SceneView* s, int tri, int slot, float u, float v, float* albedo) {
  const DeviceMaterial mat = scl_material(s, tri);
  albedo[0] = mat.albedo[0], albedo[1] = mat.albedo[1], albedo[2] = mat.albedo[2];
  const DeviceInstanceShading sh = s->shading[slot];
  const uint in_mesh = (uint)tri - s->instances[slot].triangle_base;
  const float w = 1.0f - u - v;
  if (sh.color_base != SCL_NO_HIT) {
    global const TriangleColors* c = s->tri_colors + sh.color_base + in_mesh;
    for (int k = 0; k < 3; ++k) albedo[k] *= w * c->c0[k] + u * c->c1[k] + v * c->c2[k];
  }
  if (mat.texture != SCL_NO_HIT) {
    float tu = 0.0f, tv = 0.0f;
    if (sh.uv_base != SCL_NO_HIT) {
      global const TriangleUvs* t = s->tri_uvs + sh.uv_base + in_mesh;
      tu = w * t->uv0[0] + u * t->uv1[0] + v * t->uv2[0];
      tv = w * t->uv0[1] + u * t->uv1[1] + v * t->uv2[1];
    }
    float texel[3];
    scl_texture_bilinear(s->textures + mat.texture, s->texels, tu, tv, texel);
    for (int k = 0; k < 3; ++k) albedo[k] *= texel[k];
  }
}

/* World unit normal of a hit (above) of the ray (dx, dy, dz), fired at
 * fraction f of the window when timed. */
SCL_INLINE void scl_surface_normal(const SceneView* s, int tri, int slot, float u, float v, float dx, float dy,
                                   float dz, int timed, float f, float* out) {
  const uint normal_base = s->shading[slot].normal_base;
  if (normal_base == SCL_NO_HIT) {
    scl_hit_normal(s, tri, slot, 0, dx, dy, dz, timed, f, out);
    return;
  }
  global const TriangleNormals* c = s->tri_normals + normal_base + ((uint)tri - s->instances[slot].triangle_base);
  const float w = 1.0f - u - v;
  float n[3];
  for (int k = 0; k < 3; ++k) n[k] = w * c->n0[k] + u * c->n1[k] + v * c->n2[k];
  scl_hit_normal(s, tri, slot, n, dx, dy, dz, timed, f, out);
}

#endif
