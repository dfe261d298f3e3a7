/* Camera image filters (sensors/camera_filters.hpp): the device stages of the
 * report's Figure 2.3 chain. Every image is row-major float, width x height
 * pixels of `comps` interleaved components; one work-item per output pixel
 * (per value for the point-wise encodings). Scalars come as kernel
 * arguments, so no struct is shared with the host. */
#include "philox.h"

/* Box reduction: dst pixel (x, y) is the mean of the factor x factor block
 * of src at (x * factor, y * factor). */
kernel void image_box_downsample(global const float* src, global float* dst, uint src_width,
                                 uint dst_width, uint dst_height, uint comps, uint factor,
                                 float inv_area) {
  const uint i = (uint)get_global_id(0);
  if (i >= dst_width * dst_height) return;
  const uint x = i % dst_width, y = i / dst_width;
  for (uint c = 0; c < comps; ++c) {
    float sum = 0.0f;
    for (uint dy = 0; dy < factor; ++dy) {
      const global float* row = src + ((size_t)(y * factor + dy) * src_width + x * factor) * comps + c;
      for (uint dx = 0; dx < factor; ++dx) sum += row[(size_t)dx * comps];
    }
    dst[(size_t)i * comps + c] = sum * inv_area;
  }
}

/* Bilinear resampling with pixel centres aligned: source coordinate
 * s = (d + 0.5) * (src / dst) - 0.5, clamped to [0, src - 1]. */
kernel void image_resize_bilinear(global const float* src, global float* dst, uint src_width,
                                  uint src_height, uint dst_width, uint dst_height, uint comps,
                                  float scale_x, float scale_y) {
  const uint i = (uint)get_global_id(0);
  if (i >= dst_width * dst_height) return;
  const uint x = i % dst_width, y = i / dst_width;
  const float sx = clamp(((float)x + 0.5f) * scale_x - 0.5f, 0.0f, (float)(src_width - 1));
  const float sy = clamp(((float)y + 0.5f) * scale_y - 0.5f, 0.0f, (float)(src_height - 1));
  const uint x0 = min((uint)sx, src_width - 1), y0 = min((uint)sy, src_height - 1);
  const uint x1 = min(x0 + 1, src_width - 1), y1 = min(y0 + 1, src_height - 1);
  const float fx = sx - (float)x0, fy = sy - (float)y0;
  const global float* r0 = src + (size_t)y0 * src_width * comps;
  const global float* r1 = src + (size_t)y1 * src_width * comps;
  for (uint c = 0; c < comps; ++c) {
    const float a = r0[(size_t)x0 * comps + c], b = r0[(size_t)x1 * comps + c];
    const float d = r1[(size_t)x0 * comps + c], e = r1[(size_t)x1 * comps + c];
    const float top = a + (b - a) * fx, bottom = d + (e - d) * fx;
    dst[(size_t)i * comps + c] = top + (bottom - top) * fy;
  }
}

/* Additive Gaussian noise, in place, on the channel's values (pixel-major,
 * component-minor; `count` of them). Value i becomes
 *   v += sqrt(var) * z,  var = sigma2_sq + sigma1_sq * max(v, 0)
 * (AWGN: sigma1_sq = 0; eq. 3.5: both), where z is normal (i / 16) % 4 of
 * scl_gaussian4(Philox(stream, frame, element = (i / 64) * 16 + i % 16,
 * draw = draw_base)). So 64 neighbouring values share 16 Philox calls and are
 * read and written as four contiguous 16-value vectors. A work-item takes
 * SCL_PACKET of those elements (4 SCL_PACKET values) and draws for them in
 * SCL_PACKET-wide vectors: the same Philox rounds and Box-Muller as
 * philox.h, lane by lane, with the devices' native log / sqrt / sin / cos
 * (a few ulps do not matter to noise; the scalar one-pixel form, which PoCL
 * does not vectorise, cost more than the camera). */
#ifndef SCL_PACKET
#define SCL_PACKET 1
#endif
#define SCL_IMG_CAT_(a, b) a##b
#define SCL_IMG_CAT(a, b) SCL_IMG_CAT_(a, b)
#if SCL_PACKET == 1
typedef uint uintP;
typedef float floatP;
#define SCL_LANES ((uintP)0)
#define SCL_TO_FLOATP(x) convert_float(x)
#define SCL_LOADP(p) ((p)[0])
#define SCL_STOREP(x, p) ((p)[0] = (x))
#else
typedef SCL_IMG_CAT(uint, SCL_PACKET) uintP;
typedef SCL_IMG_CAT(float, SCL_PACKET) floatP;
#define SCL_TO_FLOATP(x) SCL_IMG_CAT(convert_float, SCL_PACKET)(x)
#define SCL_LOADP(p) SCL_IMG_CAT(vload, SCL_PACKET)(0, (p))
#define SCL_STOREP(x, p) SCL_IMG_CAT(vstore, SCL_PACKET)((x), 0, (p))
#if SCL_PACKET == 4
#define SCL_LANES ((uintP)(0, 1, 2, 3))
#elif SCL_PACKET == 8
#define SCL_LANES ((uintP)(0, 1, 2, 3, 4, 5, 6, 7))
#elif SCL_PACKET == 16
#define SCL_LANES ((uintP)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15))
#else
#error "SCL_PACKET must be 1, 4, 8 or 16"
#endif
#endif
/* Philox's 32 x 32 -> 64-bit products per lane as mul_hi and the wrapping
 * product: exact, and no 64-bit vectors, whose ulong8 is wider than AVX2's
 * registers (clang's -Wpsabi, an error under -Werror). */
#define SCL_MULHI_P(a, b) mul_hi((a), (b))
#define SCL_MUL_P(a, b) ((a) * (b))

/* The display encodings of clamp(v, 0, 1) (image_encode, and image_noise
 * when a noise filter takes the encoding after it), for v of
 * type T: float or floatP. One expression for every kernel that encodes. */
#define SCL_ENCODE_NONE 0u
#define SCL_ENCODE_GAMMA 1u /* v^inv_gamma */
#define SCL_ENCODE_SRGB 2u  /* IEC 61966-2-1 */
#define SCL_GAMMA_OF(T, v, inv_gamma) ((v) > 0.0f ? pow((v), (T)(inv_gamma)) : (T)(0.0f))
/* sRGB's v^(1/2.4) as v^(1/4) v^(1/6) = sqrt(sqrt(v)) cbrt(sqrt(v)), a few
 * ulps from pow: PoCL's pow costs five times the noise kernel per value. */
#define SCL_SRGB_OF(T, v) \
  ((v) <= 0.0031308f ? 12.92f * (v) : 1.055f * (sqrt(sqrt(v)) * cbrt(sqrt(v))) - 0.055f)
#define SCL_ENCODED(T, v, encoding, inv_gamma) \
  ((encoding) == SCL_ENCODE_SRGB ? SCL_SRGB_OF(T, v) : SCL_GAMMA_OF(T, v, inv_gamma))

/* Values i .. i + SCL_PACKET - 1 encoded (image_encode, image_noise);
 * values whose component (index % comps) is >= colour_comps (alpha) are
 * only clamped. */
inline floatP scl_encode_packet(floatP x, size_t i, uint encoding, float inv_gamma, uint comps, uint colour_comps) {
  const floatP c = clamp(x, 0.0f, 1.0f);
  const floatP e = SCL_ENCODED(floatP, c, encoding, inv_gamma);
  if (colour_comps >= comps) return e;
  const uintP component = ((uintP)((uint)(i % comps)) + SCL_LANES) % comps;
  return select(e, c, component >= colour_comps);
}

inline float scl_encode_value(float x, size_t i, uint encoding, float inv_gamma, uint comps, uint colour_comps) {
  const float c = clamp(x, 0.0f, 1.0f);
  return i % comps >= colour_comps ? c : SCL_ENCODED(float, c, encoding, inv_gamma);
}

/* encoding: SCL_ENCODE_NONE, or the encoding that follows the noise in the
 * chain, applied in the same pass (the values are read and written once);
 * inv_gamma, comps and colour_comps as image_encode takes them. */
kernel void image_noise(global float* image, uint count, float sigma1_sq, float sigma2_sq, ulong stream,
                        ulong frame, uint draw_base, uint encoding, float inv_gamma, uint comps, uint colour_comps) {
  const uint e0 = (uint)get_global_id(0) * SCL_PACKET; /* first element */
  const uint block = e0 / 16, lane0 = e0 % 16;          /* its 64-value block, first lane in it */
  const size_t base = (size_t)block * 64 + lane0;       /* value of (e0, word 0) */
  if (base >= count) return;
  const SclKey key = scl_philox_key(stream);
  uintP c0 = (uintP)((uint)frame), c1 = (uintP)((uint)(frame >> 32)), c2 = (uintP)(e0) + SCL_LANES,
        c3 = (uintP)(draw_base);
  uint k0 = key.v[0], k1 = key.v[1];
  SCL_PHILOX4X32_10_WORDS(uintP, SCL_MULHI_P, SCL_MUL_P, c0, c1, c2, c3, k0, k1)
  floatP z[4];
  SCL_BOX_MULLER_WORDS(floatP, SCL_TO_FLOATP, native_log, native_sqrt, native_sin, native_cos, c0, c1, z[0], z[1])
  SCL_BOX_MULLER_WORDS(floatP, SCL_TO_FLOATP, native_log, native_sqrt, native_sin, native_cos, c2, c3, z[2], z[3])
  for (uint k = 0; k < 4; ++k) {
    const size_t i = base + (size_t)k * 16; /* value of (e0, word k); lanes follow contiguously */
    if (i >= count) break;
    global float* v = image + i;
    if (i + SCL_PACKET <= count) {
      const floatP x = SCL_LOADP(v);
      const floatP y = x + sqrt(sigma2_sq + sigma1_sq * fmax(x, 0.0f)) * z[k];
      SCL_STOREP(encoding ? scl_encode_packet(y, i, encoding, inv_gamma, comps, colour_comps) : y, v);
    } else {
      float zs[SCL_PACKET];
      SCL_STOREP(z[k], zs);
      for (uint l = 0; i + l < count; ++l) {
        const float y = v[l] + sqrt(sigma2_sq + sigma1_sq * fmax(v[l], 0.0f)) * zs[l];
        v[l] = encoding ? scl_encode_value(y, i + l, encoding, inv_gamma, comps, colour_comps) : y;
      }
    }
  }
}

/* Gamma (SCL_ENCODE_GAMMA: clamp(v, 0, 1)^inv_gamma, every value) or the
 * sRGB curve (SCL_ENCODE_SRGB on clamp(v, 0, 1); components >= colour_comps,
 * alpha, only clamped), in place. A work-item encodes SCL_PACKET contiguous
 * values as one vector: one value per work-item is not vectorised by PoCL
 * and cost 20 ns a value. */
kernel void image_encode(global float* image, uint count, uint encoding, float inv_gamma, uint comps,
                         uint colour_comps) {
  const size_t i = (size_t)get_global_id(0) * SCL_PACKET;
  if (i >= count) return;
  global float* v = image + i;
  if (i + SCL_PACKET <= count) {
    SCL_STOREP(scl_encode_packet(SCL_LOADP(v), i, encoding, inv_gamma, comps, colour_comps), v);
    return;
  }
  for (uint l = 0; i + l < count; ++l) v[l] = scl_encode_value(v[l], i + l, encoding, inv_gamma, comps, colour_comps);
}

/* Weighted sum of the first three components into one. */
kernel void image_grayscale(global const float* src, global float* dst, uint pixels, uint comps,
                            float wr, float wg, float wb) {
  const uint p = (uint)get_global_id(0);
  if (p >= pixels) return;
  const global float* s = src + (size_t)p * comps;
  dst[p] = wr * s[0] + wg * s[1] + wb * s[2];
}
