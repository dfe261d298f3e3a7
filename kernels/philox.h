/* Counter-based random numbers: Philox4x32-10 (Salmon, Moraes, Dror, Shaw,
 * "Parallel random numbers: as easy as 1, 2, 3", SC 2011; as in Random123).
 * One definition, compiled as C++ on the host and as OpenCL C on devices.
 *
 * Keying convention of the project (every stochastic effect uses it, so a
 * frame is reproducible from (seed, sensor, frame) alone, on any device and
 * any number of devices, whatever the work split):
 *
 *   key     = { lo32(stream), hi32(stream) }
 *   counter = { lo32(frame), hi32(frame), element, draw }
 *
 *   stream   64-bit noise stream of one sensor: a hash of the run's seed, the
 *            manager's name and the sensor's name (sensorcl::noise_stream in
 *            engine/noise_stream.hpp), computed on the host once per sensor.
 *            A sensor's noise therefore depends on what the user named, never
 *            on the order sensors were added or on other sensors of the rig.
 *   frame    64-bit frame index
 *   element  pixel / ray / point index within the frame
 *   draw     stream index for that element: each call yields 4 words, so an
 *            element needing more than 4 words uses draw 0, 1, 2...; effects
 *            that must not share numbers use disjoint draw ranges.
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

/* Philox4x32-10 on the counter words (c0, c1, c2, c3) in place, key words
 * (k0, k1) (modified). Written once for any 32-bit lane type T: uint here,
 * uint16 in kernels that draw for 16 elements at once (kernels/image.cl);
 * MULHI(a, b) is the high word of a * b, MUL(a, b) the low word. */
#define SCL_PHILOX4X32_10_WORDS(T, MULHI, MUL, c0, c1, c2, c3, k0, k1)          \
  for (int scl_round_ = 0; scl_round_ < 10; ++scl_round_) {                   \
    if (scl_round_ > 0) {                                                     \
      (k0) += SCL_PHILOX_W0;                                                  \
      (k1) += SCL_PHILOX_W1;                                                  \
    }                                                                         \
    const T scl_lo0_ = MUL((T)SCL_PHILOX_M0, (c0));                           \
    const T scl_hi0_ = MULHI((T)SCL_PHILOX_M0, (c0));                         \
    const T scl_lo1_ = MUL((T)SCL_PHILOX_M1, (c2));                           \
    const T scl_hi1_ = MULHI((T)SCL_PHILOX_M1, (c2));                         \
    (c0) = scl_hi1_ ^ (c1) ^ (k0);                                            \
    (c1) = scl_lo1_;                                                          \
    (c2) = scl_hi0_ ^ (c3) ^ (k1);                                            \
    (c3) = scl_lo0_;                                                          \
  }

SCL_PHILOX_FN uint scl_mul_lo32(uint a, uint b) { return a * b; }
SCL_PHILOX_FN uint scl_mul_hi32(uint a, uint b) {
  uint hi = 0;
  (void)scl_mulhilo32(a, b, &hi);
  return hi;
}

/* Philox4x32 with 10 rounds: the Random123 philox4x32_10(ctr, key). */
SCL_PHILOX_FN SclU32x4 scl_philox4x32_10(SclU32x4 counter, SclKey key) {
  uint k0 = key.v[0], k1 = key.v[1];
  SCL_PHILOX4X32_10_WORDS(uint, scl_mul_hi32, scl_mul_lo32, counter.v[0], counter.v[1], counter.v[2], counter.v[3],
                          k0, k1)
  return counter;
}

/* The project key of a sensor's noise stream: compute once per launch. */
SCL_PHILOX_FN SclKey scl_philox_key(ulong stream) {
  SclKey k = {{(uint)stream, (uint)(stream >> 32)}};
  return k;
}

/* The project counter for (frame, element, draw). */
SCL_PHILOX_FN SclU32x4 scl_philox_counter(ulong frame, uint element, uint draw) {
  SclU32x4 c = {{(uint)frame, (uint)(frame >> 32), element, draw}};
  return c;
}

/* Four independent uniform 32-bit words for (stream, frame, element, draw). */
SCL_PHILOX_FN SclU32x4 scl_random_u32x4(ulong stream, ulong frame, uint element, uint draw) {
  return scl_philox4x32_10(scl_philox_counter(frame, element, draw), scl_philox_key(stream));
}

/* Uniform float in (0, 1] from the top 24 bits: ((x >> 8) + 1) * 2^-24.
 * Exact (every value is a float), never 0, so log() is always finite. */
#define SCL_PHILOX_TO_FLOAT(x) ((float)(x))
#define SCL_UNIT_FLOAT_WORDS(TO_F, x) (TO_F(((x) >> 8) + 1u) * 0x1.0p-24f)
SCL_PHILOX_FN float scl_u32_to_unit_float(uint x) { return SCL_UNIT_FLOAT_WORDS(SCL_PHILOX_TO_FLOAT, x); }

/* Box-Muller: two independent standard normals from two uniform words.
 * radius from a (in (0,1], so |z| <= sqrt(-2 ln 2^-24) ~ 5.77), angle from b.
 * Written once for any lane type: F the float type, TO_F the conversion of
 * the (integer) 24-bit values to F, a and b the words. */
#define SCL_BOX_MULLER_WORDS(F, TO_F, LOG, SQRT, SIN, COS, a, b, z0, z1)       \
  {                                                                         \
    const F scl_u_ = SCL_UNIT_FLOAT_WORDS(TO_F, a);                          \
    const F scl_angle_ = SCL_UNIT_FLOAT_WORDS(TO_F, b) * 6.28318530717958647692f; \
    const F scl_r_ = SQRT(-2.0f * LOG(scl_u_));                             \
    (z0) = scl_r_ * COS(scl_angle_);                                        \
    (z1) = scl_r_ * SIN(scl_angle_);                                        \
  }
SCL_PHILOX_MATH void scl_box_muller(uint a, uint b, float* z0, float* z1) {
  float r0 = 0.0f, r1 = 0.0f;
  SCL_BOX_MULLER_WORDS(float, SCL_PHILOX_TO_FLOAT, SCL_PHILOX_LOG, SCL_PHILOX_SQRT, SCL_PHILOX_SIN, SCL_PHILOX_COS, a,
                       b, r0, r1)
  *z0 = r0;
  *z1 = r1;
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
