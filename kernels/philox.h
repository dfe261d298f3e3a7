/* Counter-based random numbers: Philox4x32-10 (Salmon, Moraes, Dror, Shaw,
 * "Parallel random numbers: as easy as 1, 2, 3", SC 2011; as in Random123).
 * One definition, compiled as C++ on the host and as OpenCL C on devices.
 *
 * Keying convention of the project (every stochastic effect uses it, so a
 * frame is reproducible from (seed, sensor, frame) alone, on any device and
 * any number of devices, whatever the work split):
 *
 *   key     = { lo32(seed) ^ scl_hash_u32(sensor), hi32(seed) }
 *   counter = { lo32(frame), hi32(frame), element, draw }
 *
 *   seed     64-bit global seed of the run
 *   sensor   sensor id (hashed, so ids 0, 1, 2... are far apart in key space)
 *   frame    64-bit frame index
 *   element  pixel / ray / point index within the frame
 *   draw     stream index for that element: each call yields 4 words, so an
 *            element needing more than 4 words uses draw 0, 1, 2...; effects
 *            that must not share numbers use disjoint draw ranges.
 *
 * Two different (seed, sensor) pairs give the same key only when
 * lo32(seed) ^ lo32(seed') == hash(sensor) ^ hash(sensor') with equal high
 * halves: the 96 input bits fold into a 64-bit key, as expected.
 *
 * Determinism: the u32 outputs (scl_philox4x32_10, scl_random_u32x4) and the
 * unit floats (scl_u32_to_unit_float, exact integer arithmetic) are
 * bit-identical on host and every device. The normals (scl_box_muller and
 * wrappers) use log, sqrt, sin and cos, whose last bits differ between the
 * host libm and OpenCL builtins (OpenCL 1.2 allows 3-4 ulp): they are
 * identical between runs on devices of the same kind, and host vs device
 * agree within a few ulps (|z| <= 5.8, so within ~1e-5 absolute).
 *
 * Host: everything lives in namespace sensorcl; the integer part is
 * constexpr. Device: plain inline functions, no vector types in the
 * interface (SclU32x4 / SclKey are scalar arrays, one layout on both sides). */
#ifndef SENSORCL_KERNELS_PHILOX_H
#define SENSORCL_KERNELS_PHILOX_H
#include "shared.h"

#ifdef __OPENCL_C_VERSION__
#define SCL_PHILOX_FN inline
#define SCL_PHILOX_MATH inline
#define SCL_PHILOX_LOG(x) log(x)
#define SCL_PHILOX_SQRT(x) sqrt(x)
#define SCL_PHILOX_SIN(x) sin(x)
#define SCL_PHILOX_COS(x) cos(x)
#else
#include <cmath>
#define SCL_PHILOX_FN constexpr inline
#define SCL_PHILOX_MATH inline
/* std:: float overloads, i.e. logf, sqrtf, sinf, cosf (never the double ones). */
#define SCL_PHILOX_LOG(x) std::log(x)
#define SCL_PHILOX_SQRT(x) std::sqrt(x)
#define SCL_PHILOX_SIN(x) std::sin(x)
#define SCL_PHILOX_COS(x) std::cos(x)
SCL_NAMESPACE_BEGIN
using ulong = std::uint64_t;
SCL_NAMESPACE_END
#endif

SCL_NAMESPACE_BEGIN

typedef struct SclU32x4 {
  uint v[4];
} SclU32x4;

typedef struct SclKey {
  uint v[2];
} SclKey;

#define SCL_PHILOX_M0 0xD2511F53u
#define SCL_PHILOX_M1 0xCD9E8D57u
#define SCL_PHILOX_W0 0x9E3779B9u /* golden ratio */
#define SCL_PHILOX_W1 0xBB67AE85u /* sqrt(3) - 1 */

/* Full 32x32 -> 64 product: returns the low word, stores the high word. */
SCL_PHILOX_FN uint scl_mulhilo32(uint a, uint b, uint* hi) {
#ifdef __OPENCL_C_VERSION__
  *hi = mul_hi(a, b);
  return a * b;
#else
  const std::uint64_t p = (std::uint64_t)a * b;
  *hi = (uint)(p >> 32);
  return (uint)p;
#endif
}

SCL_PHILOX_FN SclU32x4 scl_philox4x32_round(SclU32x4 c, SclKey k) {
  uint hi0 = 0, hi1 = 0;
  const uint lo0 = scl_mulhilo32(SCL_PHILOX_M0, c.v[0], &hi0);
  const uint lo1 = scl_mulhilo32(SCL_PHILOX_M1, c.v[2], &hi1);
  SclU32x4 r = {{hi1 ^ c.v[1] ^ k.v[0], lo1, hi0 ^ c.v[3] ^ k.v[1], lo0}};
  return r;
}

/* Philox4x32 with 10 rounds: the Random123 philox4x32_10(ctr, key). */
SCL_PHILOX_FN SclU32x4 scl_philox4x32_10(SclU32x4 counter, SclKey key) {
  SclU32x4 c = scl_philox4x32_round(counter, key);
  for (int i = 1; i < 10; ++i) {
    key.v[0] += SCL_PHILOX_W0;
    key.v[1] += SCL_PHILOX_W1;
    c = scl_philox4x32_round(c, key);
  }
  return c;
}

/* Avalanching 32-bit mix (MurmurHash3 fmix32), used on sensor ids. */
SCL_PHILOX_FN uint scl_hash_u32(uint x) {
  x ^= x >> 16;
  x *= 0x85EBCA6Bu;
  x ^= x >> 13;
  x *= 0xC2B2AE35u;
  x ^= x >> 16;
  return x;
}

/* The project key for (seed, sensor): compute once per launch. */
SCL_PHILOX_FN SclKey scl_philox_key(ulong seed, uint sensor) {
  SclKey k = {{(uint)seed ^ scl_hash_u32(sensor), (uint)(seed >> 32)}};
  return k;
}

/* The project counter for (frame, element, draw). */
SCL_PHILOX_FN SclU32x4 scl_philox_counter(ulong frame, uint element, uint draw) {
  SclU32x4 c = {{(uint)frame, (uint)(frame >> 32), element, draw}};
  return c;
}

/* Four independent uniform 32-bit words for (seed, sensor, frame, element, draw). */
SCL_PHILOX_FN SclU32x4 scl_random_u32x4(ulong seed, uint sensor, ulong frame, uint element,
                                        uint draw) {
  return scl_philox4x32_10(scl_philox_counter(frame, element, draw),
                           scl_philox_key(seed, sensor));
}

/* Uniform float in (0, 1] from the top 24 bits: ((x >> 8) + 1) * 2^-24.
 * Exact (every value is a float), never 0, so log() is always finite. */
SCL_PHILOX_FN float scl_u32_to_unit_float(uint x) {
  return (float)((x >> 8) + 1u) * 0x1.0p-24f;
}

/* Box-Muller: two independent standard normals from two uniform words.
 * radius from a (in (0,1], so |z| <= sqrt(-2 ln 2^-24) ~ 5.77), angle from b. */
SCL_PHILOX_MATH void scl_box_muller(uint a, uint b, float* z0, float* z1) {
  const float u = scl_u32_to_unit_float(a);
  const float angle = scl_u32_to_unit_float(b) * 6.28318530717958647692f;
  const float r = SCL_PHILOX_SQRT(-2.0f * SCL_PHILOX_LOG(u));
  *z0 = r * SCL_PHILOX_COS(angle);
  *z1 = r * SCL_PHILOX_SIN(angle);
}

/* Two standard normals from words 0 and 1 of a Philox output. */
SCL_PHILOX_MATH void scl_gaussian2(SclU32x4 r, float* z0, float* z1) {
  scl_box_muller(r.v[0], r.v[1], z0, z1);
}

/* Four standard normals from all four words of a Philox output. */
SCL_PHILOX_MATH void scl_gaussian4(SclU32x4 r, float* z) {
  scl_box_muller(r.v[0], r.v[1], &z[0], &z[1]);
  scl_box_muller(r.v[2], r.v[3], &z[2], &z[3]);
}

SCL_NAMESPACE_END

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::SclU32x4) == 16 && sizeof(sensorcl::SclKey) == 8);
#endif

#endif
