/* Test probe of kernels/lens.h: the ray of every point of an nx x ny lattice
 * of image points (x0 + step u, y0 + step v), u < nx, v < ny.
 * out[3 (v nx + u) + 0..2] = unit direction (sensor frame, x forward).
 * Pixel centres: x0 = y0 = 0.5, step = 1, nx = width, ny = height;
 * pixel corners: x0 = y0 = 0, step = 1, nx = width + 1, ny = height + 1. */
#include "lens.h"

kernel void lens_probe(LensParams params, global float* out, uint nx, uint ny, float x0, float y0,
                       float step) {
  const uint i = (uint)get_global_id(0);
  if (i >= nx * ny) return;
  const uint u = i % nx, v = i / nx;
  const LensDir d = scl_lens_direction(&params, x0 + step * (float)u, y0 + step * (float)v);
  out[3 * i + 0] = d.x;
  out[3 * i + 1] = d.y;
  out[3 * i + 2] = d.z;
}
