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

/* Additive Gaussian noise, in place. Per pixel p and component c:
 *   v += sqrt(var) * z,  var = sigma2_sq + sigma1_sq * max(v, 0)
 * (AWGN: sigma1_sq = 0; eq. 3.5: both). z is normal c % 4 of
 * scl_gaussian4(Philox(seed, sensor, frame, element = p, draw = draw_base + c / 4)). */
kernel void image_noise(global float* image, uint pixels, uint comps, float sigma1_sq,
                        float sigma2_sq, ulong seed, uint sensor, ulong frame, uint draw_base) {
  const uint p = (uint)get_global_id(0);
  if (p >= pixels) return;
  const SclKey key = scl_philox_key(seed, sensor);
  global float* v = image + (size_t)p * comps;
  float z[4];
  for (uint c = 0; c < comps; ++c) {
    if (c % 4 == 0)
      scl_gaussian4(scl_philox4x32_10(scl_philox_counter(frame, p, draw_base + c / 4), key), z);
    const float l = v[c];
    const float var = sigma2_sq + sigma1_sq * fmax(l, 0.0f);
    v[c] = l + sqrt(var) * z[c % 4];
  }
}

/* Power-law encoding in place: v = clamp(v, 0, 1)^inv_gamma. */
kernel void image_gamma(global float* image, uint count, float inv_gamma) {
  const uint i = (uint)get_global_id(0);
  if (i >= count) return;
  const float v = clamp(image[i], 0.0f, 1.0f);
  image[i] = v > 0.0f ? pow(v, inv_gamma) : 0.0f;
}

/* sRGB transfer function (IEC 61966-2-1) in place, on clamp(v, 0, 1);
 * components >= colour_comps (alpha) are only clamped. */
kernel void image_srgb(global float* image, uint count, uint comps, uint colour_comps) {
  const uint i = (uint)get_global_id(0);
  if (i >= count) return;
  const float v = clamp(image[i], 0.0f, 1.0f);
  if (i % comps >= colour_comps) {
    image[i] = v;
    return;
  }
  image[i] = v <= 0.0031308f ? 12.92f * v : 1.055f * pow(v, 1.0f / 2.4f) - 0.055f;
}

/* Weighted sum of the first three components into one. */
kernel void image_grayscale(global const float* src, global float* dst, uint pixels, uint comps,
                            float wr, float wg, float wb) {
  const uint p = (uint)get_global_id(0);
  if (p >= pixels) return;
  const global float* s = src + (size_t)p * comps;
  dst[p] = wr * s[0] + wg * s[1] + wb * s[2];
}
