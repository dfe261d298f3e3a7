/* Camera lens models: the ray direction of a point of the image.
 * One definition, compiled as OpenCL C in every camera kernel and as C++ on
 * the host (sensors/lens.cpp uses it for ray_direction() and to validate a
 * lens before it reaches a device). Scalar float math only; the host maps
 * the math calls to the std:: float overloads.
 *
 * Image coordinates are continuous: pixel (u, v) (u right, v down) covers
 * [u, u + 1) x [v, v + 1), its centre is (u + 0.5, v + 0.5); the image spans
 * [0, width] x [0, height] and the principal point is (cx, cy).
 * Directions are unit vectors in the sensor frame: x forward (the optical
 * axis), y left, z up. Write a = (px - cx) / fx, b = (py - cy) / fy
 * (optical convention: a right, b down).
 *
 * SCL_LENS_PINHOLE       d ~ (1, -a, -b), fx = fy = (w/2) / tan(hfov/2):
 *                        the depth camera's rays exactly.
 * SCL_LENS_FOV           the FOV lens of report eq. 3.2, omega = hfov/2.
 *                        Eq. 3.2 in the report's variables: x1 = a / tan w,
 *                        y1 = b / tan w (so x1 = +-1 on the left/right image
 *                        edges), r1 = |(x1, y1)|, r2 = tan(r1 tan w) / tan w,
 *                        s = tan(tan w) / tan w, (x2, y2) = (x1, y1) r2 / (r1 s),
 *                        and the ray is d ~ (1, -x2 tan w, -y2 tan w).
 *                        Substituting rho = r1 tan w = |(a, b)|:
 *                          d ~ (1, -a g, -b g),  g = tan(rho) / (rho s),
 *                        i.e. the ray's angle theta off the axis obeys
 *                          tan(theta) = tan(rho) / s.
 *                        Scaling (the role of s): on the horizontal edges
 *                        rho = tan w, so tan(theta) = tan(tan w) / s = tan w
 *                        and theta = w = hfov/2 exactly: the edge columns
 *                        (pixel EDGES px = 0 and px = width, on the row
 *                        py = cy) see exactly -+hfov/2. Without s the edge
 *                        would see atan(tan(tan w)) = tan w != w. Inside, g < 1
 *                        (tan(x)/x grows), so the centre is magnified: barrel
 *                        distortion. Needs rho < pi/2 on the whole image
 *                        (checked on the host), hence hfov < 2 atan(pi/2).
 * SCL_LENS_BROWN_CONRADY the ray is the inverse of the radial-tangential
 *                        distortion (OpenCV's convention)
 *                          r2 = x^2 + y^2, R = 1 + k1 r2 + k2 r2^2 + k3 r2^3
 *                          a = x R + 2 p1 x y + p2 (r2 + 2 x^2)
 *                          b = y R + p1 (r2 + 2 y^2) + 2 p2 x y
 *                        solved for (x, y) by SCL_LENS_NEWTON_STEPS Newton
 *                        steps from (a, b); d ~ (1, -x, -y). fx = fy as the
 *                        pinhole. Accuracy: on an image the host accepted
 *                        (make_lens checks convergence and invertibility) the
 *                        solution is float-rounding exact: re-distorting it
 *                        lands within ~1e-6 * fx px of the pixel (~1e-4 px
 *                        for fx ~ 100s-1000s).
 * SCL_LENS_EQUIDISTANT   fisheye r = f theta: theta = |(a, b)| with
 *                        fx = fy = f = width / hfov (px per radian), so the
 *                        edges px = 0, width see theta = hfov/2 (may exceed 90
 *                        degrees); d = (cos theta, -sin(theta) a / theta,
 *                        -sin(theta) b / theta).
 *
 * Call with a pointer to a private copy (a kernel argument passed by value).
 */
#ifndef SENSORCL_KERNELS_LENS_H
#define SENSORCL_KERNELS_LENS_H
#include "shared.h"

#ifdef __OPENCL_C_VERSION__
#define SCL_LENS_FN inline
#define SCL_LENS_SQRT(x) sqrt(x)
#define SCL_LENS_TAN(x) tan(x)
#define SCL_LENS_SIN(x) sin(x)
#define SCL_LENS_COS(x) cos(x)
#define SCL_LENS_FABS(x) fabs(x)
#else
#include <cmath>
#define SCL_LENS_FN inline
/* std:: float overloads (sqrtf, tanf, ...), as the device computes in float. */
#define SCL_LENS_SQRT(x) std::sqrt(x)
#define SCL_LENS_TAN(x) std::tan(x)
#define SCL_LENS_SIN(x) std::sin(x)
#define SCL_LENS_COS(x) std::cos(x)
#define SCL_LENS_FABS(x) std::fabs(x)
#endif

#define SCL_LENS_PINHOLE 0u
#define SCL_LENS_FOV 1u
#define SCL_LENS_BROWN_CONRADY 2u
#define SCL_LENS_EQUIDISTANT 3u
#define SCL_LENS_MODEL_COUNT 4u
/* Newton steps of the Brown-Conrady inversion (quadratic convergence: 3-4
 * reach float precision for realistic lenses; the rest is margin). */
#define SCL_LENS_NEWTON_STEPS 8

SCL_NAMESPACE_BEGIN

/* Built by make_lens() (sensors/lens.hpp); all angles in radians. */
typedef struct LensParams {
  uint model;      /* SCL_LENS_* */
  uint width;      /* px */
  uint height;     /* px */
  uint pad0;
  float fx;        /* px: pinhole focal length, or f of the equidistant lens (px/rad) */
  float fy;
  float cx;        /* principal point, px (continuous coordinates) */
  float cy;
  float k1;        /* Brown-Conrady radial */
  float k2;
  float k3;
  float p1;        /* Brown-Conrady tangential */
  float p2;
  float fov_inv_s; /* FOV lens: 1 / s = tan(w) / tan(tan(w)) */
  float pad1[2];
} LensParams;

/* A unit direction in the sensor frame. */
typedef struct LensDir {
  float x;
  float y;
  float z;
} LensDir;

SCL_LENS_FN LensDir scl_lens_unit(float x, float y, float z) {
  const float inv = 1.0f / SCL_LENS_SQRT(x * x + y * y + z * z);
  LensDir d;
  d.x = x * inv;
  d.y = y * inv;
  d.z = z * inv;
  return d;
}

/* Brown-Conrady forward model at the undistorted normalised point (x, y):
 * stores the distorted point and the Jacobian (j12 == j21). */
SCL_LENS_FN void scl_lens_brown_conrady(const LensParams* p, float x, float y, float* xd, float* yd,
                                        float* j11, float* j12, float* j22) {
  const float r2 = x * x + y * y;
  const float radial = 1.0f + r2 * (p->k1 + r2 * (p->k2 + r2 * p->k3));
  const float dradial = p->k1 + r2 * (2.0f * p->k2 + r2 * 3.0f * p->k3); /* dR / d(r2) */
  *xd = x * radial + 2.0f * p->p1 * x * y + p->p2 * (r2 + 2.0f * x * x);
  *yd = y * radial + p->p1 * (r2 + 2.0f * y * y) + 2.0f * p->p2 * x * y;
  *j11 = radial + 2.0f * x * x * dradial + 2.0f * p->p1 * y + 6.0f * p->p2 * x;
  *j12 = 2.0f * x * y * dradial + 2.0f * p->p1 * x + 2.0f * p->p2 * y;
  *j22 = radial + 2.0f * y * y * dradial + 6.0f * p->p1 * y + 2.0f * p->p2 * x;
}

/* Undistorts the normalised point (a, b) (Newton, fixed step count). */
SCL_LENS_FN void scl_lens_undistort(const LensParams* p, float a, float b, float* x_out, float* y_out) {
  float x = a, y = b;
  for (int i = 0; i < SCL_LENS_NEWTON_STEPS; ++i) {
    float xd, yd, j11, j12, j22;
    scl_lens_brown_conrady(p, x, y, &xd, &yd, &j11, &j12, &j22);
    const float ex = xd - a, ey = yd - b;
    const float det = j11 * j22 - j12 * j12;
    if (det != 0.0f) {
      const float inv = 1.0f / det;
      x -= (j22 * ex - j12 * ey) * inv;
      y -= (j11 * ey - j12 * ex) * inv;
    }
  }
  *x_out = x;
  *y_out = y;
}

/* The ray of image point (px, py); see the top of this file. */
SCL_LENS_FN LensDir scl_lens_direction(const LensParams* p, float px, float py) {
  const float a = (px - p->cx) / p->fx;
  const float b = (py - p->cy) / p->fy;
  if (p->model == SCL_LENS_FOV) {
    const float rho = SCL_LENS_SQRT(a * a + b * b);
    /* tan(rho) / rho; its series below 1e-3 (error < 1e-13). */
    const float t = rho > 1e-3f ? SCL_LENS_TAN(rho) / rho : 1.0f + rho * rho * (1.0f / 3.0f);
    const float g = t * p->fov_inv_s;
    return scl_lens_unit(1.0f, -a * g, -b * g);
  }
  if (p->model == SCL_LENS_BROWN_CONRADY) {
    float x, y;
    scl_lens_undistort(p, a, b, &x, &y);
    return scl_lens_unit(1.0f, -x, -y);
  }
  if (p->model == SCL_LENS_EQUIDISTANT) {
    const float theta = SCL_LENS_SQRT(a * a + b * b);
    /* sin(theta) / theta; its series below 1e-3. */
    const float sinc = theta > 1e-3f ? SCL_LENS_SIN(theta) / theta : 1.0f - theta * theta * (1.0f / 6.0f);
    LensDir d;
    d.x = SCL_LENS_COS(theta);
    d.y = -a * sinc;
    d.z = -b * sinc;
    return d;
  }
  return scl_lens_unit(1.0f, -a, -b); /* SCL_LENS_PINHOLE */
}

SCL_NAMESPACE_END

#define SCL_LENS_LAYOUT_FIELDS(X)                                                        \
  X(LensParams, model) X(LensParams, width) X(LensParams, height) X(LensParams, fx)      \
  X(LensParams, fy) X(LensParams, cx) X(LensParams, cy) X(LensParams, k1)                \
  X(LensParams, k2) X(LensParams, k3) X(LensParams, p1) X(LensParams, p2)                \
  X(LensParams, fov_inv_s) X(LensDir, x) X(LensDir, y) X(LensDir, z)
#define SCL_LENS_LAYOUT_STRUCTS(X) X(LensParams) X(LensDir)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::LensParams) == 64 && offsetof(sensorcl::LensParams, fov_inv_s) == 52);
static_assert(sizeof(sensorcl::LensDir) == 12);
#endif

#endif
