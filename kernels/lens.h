/* Camera lens models: the ray direction of a point of the image.
 * One definition, compiled as OpenCL C in every camera kernel and as C++ on
 * the host (sensors/lens.cpp uses it for ray_direction() and to validate a
 * lens before it reaches a device). Scalar float math only; the host maps
 * the math calls to the std:: float overloads.
 *
 * Image coordinates are continuous: pixel (u, v) (u right, v down) covers
 * [u, u + 1) x [v, v + 1), its centre is (u + 0.5, v + 0.5); the image spans
 * [0, width] x [0, height] and the principal point is (cx, cy). (OpenCV and
 * ROS put pixel (0, 0)'s centre at (0, 0): their cx is this cx - 0.5;
 * sensors/camera_info.hpp converts.) fx, fy, cx, cy come from make_lens
 * (sensors/lens.hpp): from a calibration, or from hfov.
 * Directions are unit vectors in the sensor frame: x forward (the optical
 * axis), y left, z up. Write a = (px - cx) / fx, b = (py - cy) / fy
 * (optical convention: a right, b down).
 *
 * SCL_LENS_PINHOLE       d ~ (1, -a, -b): the depth camera's default rays.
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
 *                        Scaling (the role of s): with fx = (w/2) / tan w, on
 *                        the horizontal edges rho = tan w, so tan(theta) =
 *                        tan(tan w) / s = tan w and theta = w = hfov/2
 *                        exactly. Inside, g < 1 (tan(x)/x grows), so the
 *                        centre is magnified: barrel distortion. Needs
 *                        rho < pi/2 on the whole image (checked on the host).
 *                        Equivalently rho = atan(s tan theta): Devernay and
 *                        Faugeras' FOV model r_d = atan(2 r_u tan(W/2)) / W
 *                        with 2 tan(W/2) = s and focal length fx W
 *                        (sensors/camera_info.hpp exports it so).
 * SCL_LENS_BROWN_CONRADY the ray is the inverse of the radial-tangential
 *                        distortion (OpenCV's plumb_bob)
 *                          r2 = x^2 + y^2, R = 1 + k1 r2 + k2 r2^2 + k3 r2^3
 *                          a = x R + 2 p1 x y + p2 (r2 + 2 x^2)
 *                          b = y R + p1 (r2 + 2 y^2) + 2 p2 x y
 *                        solved for (x, y) by SCL_LENS_NEWTON_STEPS Newton
 *                        steps from (a, b); d ~ (1, -x, -y). Accuracy: on an
 *                        image the host accepted (make_lens checks
 *                        convergence and invertibility) the solution is
 *                        float-rounding exact: re-distorting it lands within
 *                        ~1e-6 * fx px of the pixel.
 * SCL_LENS_EQUIDISTANT   fisheye (OpenCV's fisheye model, ROS "equidistant"):
 *                        theta_d = |(a, b)| = theta (1 + k1 theta^2 + k2 theta^4
 *                        + k3 theta^6 + k4 theta^8), theta the ray's angle off
 *                        the axis (solved by Newton; theta = theta_d with zero
 *                        coefficients: r = f theta), may exceed 90 degrees;
 *                        d = (cos theta, -sin(theta) a / theta_d,
 *                        -sin(theta) b / theta_d). k1..k3 live in the fields
 *                        k1..k3, k4 in k4; p1, p2 are unused.
 *
 * scl_lens_project is the inverse: the image point of a direction. The host
 * (sensors/lens.cpp) uses it for project() and camera_info(); no other copy
 * of these formulas exists outside the tests' independent references.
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
#define SCL_LENS_ATAN(x) atan(x)
#define SCL_LENS_ATAN2(y, x) atan2(y, x)
#else
#include <cmath>
#define SCL_LENS_FN inline
/* std:: float overloads (sqrtf, tanf, ...), as the device computes in float. */
#define SCL_LENS_SQRT(x) std::sqrt(x)
#define SCL_LENS_TAN(x) std::tan(x)
#define SCL_LENS_SIN(x) std::sin(x)
#define SCL_LENS_COS(x) std::cos(x)
#define SCL_LENS_FABS(x) std::fabs(x)
#define SCL_LENS_ATAN(x) std::atan(x)
#define SCL_LENS_ATAN2(y, x) std::atan2(y, x)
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
  float k1;        /* Brown-Conrady radial, or equidistant k1 */
  float k2;
  float k3;
  float p1;        /* Brown-Conrady tangential */
  float p2;
  float fov_inv_s; /* FOV lens: 1 / s = tan(w) / tan(tan(w)) */
  float k4;        /* equidistant k4 */
  float pad1;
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

/* Equidistant distortion theta -> theta_d and its derivative. */
SCL_LENS_FN float scl_lens_fisheye(const LensParams* p, float theta, float* slope) {
  const float t2 = theta * theta;
  *slope = 1.0f + t2 * (3.0f * p->k1 + t2 * (5.0f * p->k2 + t2 * (7.0f * p->k3 + t2 * 9.0f * p->k4)));
  return theta * (1.0f + t2 * (p->k1 + t2 * (p->k2 + t2 * (p->k3 + t2 * p->k4))));
}

/* The angle theta whose distortion is theta_d (Newton, fixed step count;
 * exactly theta_d when the coefficients are zero). */
SCL_LENS_FN float scl_lens_fisheye_undistort(const LensParams* p, float theta_d) {
  float theta = theta_d;
  for (int i = 0; i < SCL_LENS_NEWTON_STEPS; ++i) {
    float slope;
    const float e = scl_lens_fisheye(p, theta, &slope) - theta_d;
    if (slope > 0.0f) theta -= e / slope;
  }
  return theta;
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
    const float theta_d = SCL_LENS_SQRT(a * a + b * b);
    const float theta = scl_lens_fisheye_undistort(p, theta_d);
    /* sin(theta) / theta_d = (theta / theta_d) sinc(theta); theta / theta_d
     * -> 1 on the axis. */
    const float ratio = theta_d > 0.0f ? theta / theta_d : 1.0f;
    const float sinc = theta > 1e-3f ? SCL_LENS_SIN(theta) / theta : 1.0f - theta * theta * (1.0f / 6.0f);
    LensDir d;
    d.x = SCL_LENS_COS(theta);
    d.y = -a * (ratio * sinc);
    d.z = -b * (ratio * sinc);
    return d;
  }
  return scl_lens_unit(1.0f, -a, -b); /* SCL_LENS_PINHOLE */
}

/* The image point (px, py) of the sensor-frame direction (x, y, z) (any
 * length): the inverse of scl_lens_direction. Returns 0 (and leaves px, py
 * alone) where the lens sees nothing: x <= 0 for the pinhole, FOV and
 * Brown-Conrady lenses, exactly backwards for the fisheye. */
SCL_LENS_FN int scl_lens_project(const LensParams* p, float x, float y, float z, float* px, float* py) {
  /* Optical frame: right = -y, down = -z, forward = x. */
  const float right = -y, down = -z;
  float a, b;
  if (p->model == SCL_LENS_EQUIDISTANT) {
    const float n = SCL_LENS_SQRT(right * right + down * down);
    if (n == 0.0f && !(x > 0.0f)) return 0;
    const float theta = SCL_LENS_ATAN2(n, x);
    float slope;
    const float theta_d = scl_lens_fisheye(p, theta, &slope);
    a = n > 0.0f ? right * (theta_d / n) : 0.0f;
    b = n > 0.0f ? down * (theta_d / n) : 0.0f;
  } else {
    if (!(x > 0.0f)) return 0;
    a = right / x;
    b = down / x;
    if (p->model == SCL_LENS_FOV) {
      /* tan(theta) = tan(rho) / s  =>  rho = atan(s tan(theta)). */
      const float t = SCL_LENS_SQRT(a * a + b * b);
      const float s = 1.0f / p->fov_inv_s;
      const float scale = t > 1e-3f ? SCL_LENS_ATAN(s * t) / t : s * (1.0f - s * s * t * t * (1.0f / 3.0f));
      a *= scale;
      b *= scale;
    } else if (p->model == SCL_LENS_BROWN_CONRADY) {
      float xd, yd, j11, j12, j22;
      scl_lens_brown_conrady(p, a, b, &xd, &yd, &j11, &j12, &j22);
      a = xd;
      b = yd;
    }
  }
  *px = p->cx + p->fx * a;
  *py = p->cy + p->fy * b;
  return 1;
}

SCL_NAMESPACE_END

#define SCL_LENS_LAYOUT_FIELDS(X)                                                        \
  X(LensParams, model) X(LensParams, width) X(LensParams, height) X(LensParams, fx)      \
  X(LensParams, fy) X(LensParams, cx) X(LensParams, cy) X(LensParams, k1)                \
  X(LensParams, k2) X(LensParams, k3) X(LensParams, p1) X(LensParams, p2)                \
  X(LensParams, fov_inv_s) X(LensParams, k4) X(LensDir, x) X(LensDir, y) X(LensDir, z)
#define SCL_LENS_LAYOUT_STRUCTS(X) X(LensParams) X(LensDir)

#ifndef __OPENCL_C_VERSION__
static_assert(sizeof(sensorcl::LensParams) == 64 && offsetof(sensorcl::LensParams, fov_inv_s) == 52 &&
              offsetof(sensorcl::LensParams, k4) == 56);
static_assert(sizeof(sensorcl::LensDir) == 12);
#endif

#endif
