/* Philox probe for tests/test_rng.cpp: per element i < count, the four words
 * of scl_random_u32x4(stream, frame, i, 0) and the two normals
 * scl_gaussian2 makes from them. */
#include "philox.h"

kernel void rng_probe(ulong stream, ulong frame, uint count, global uint* out_u32,
                      global float* out_normal) {
  const uint i = (uint)get_global_id(0);
  if (i >= count) return;
  const SclU32x4 r = scl_random_u32x4(stream, frame, i, 0u);
  for (int j = 0; j < 4; ++j) out_u32[4 * (size_t)i + j] = r.v[j];
  float z0, z1;
  scl_gaussian2(r, &z0, &z1);
  out_normal[2 * (size_t)i] = z0;
  out_normal[2 * (size_t)i + 1] = z1;
}

/* Known-answer probe: out[4n..4n+3] = philox4x32_10(counters[n], keys[n]). */
kernel void rng_kat(uint count, global const uint* counters /* 4 per entry */,
                    global const uint* keys /* 2 per entry */, global uint* out) {
  const uint n = (uint)get_global_id(0);
  if (n >= count) return;
  SclU32x4 c;
  SclKey k;
  for (int j = 0; j < 4; ++j) c.v[j] = counters[4 * n + j];
  k.v[0] = keys[2 * n];
  k.v[1] = keys[2 * n + 1];
  const SclU32x4 r = scl_philox4x32_10(c, k);
  for (int j = 0; j < 4; ++j) out[4 * n + j] = r.v[j];
}
