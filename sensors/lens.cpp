#include "sensorcl/sensors/lens.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr uint32_t kMaxSize = 32768;
constexpr double kFovMargin = 1e-3;        // rho stays this far below pi/2 (tan finite)
constexpr double kMaxResidualPx = 1e-2;    // Brown-Conrady inversion check, px

std::string num(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

std::string where_of(LensModel m) { return "lens '" + std::string(lens_model_name(m)) + "'"; }

// Double-precision Brown-Conrady forward model and Jacobian (OpenCV convention).
struct Distorted {
  double x, y, j11, j12, j22;
};
Distorted distort(const Intrinsics& k, double x, double y) {
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
  const double dradial = k.k1 + r2 * (2 * k.k2 + r2 * 3 * k.k3);
  return {x * radial + 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x),
          y * radial + k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y,
          radial + 2 * x * x * dradial + 2 * k.p1 * y + 6 * k.p2 * x,
          2 * x * y * dradial + 2 * k.p1 * x + 2 * k.p2 * y,
          radial + 2 * y * y * dradial + 6 * k.p1 * y + 2 * k.p2 * x};
}

// The device's Newton inversion, run here in float on the border of the
// image (every pixel edge) and an interior grid: it must converge, land
// where the distortion is locally invertible (positive-definite-like
// Jacobian), and the radial profile must not fold anywhere up to the
// largest undistorted radius the image needs.
void check_brown_conrady(const Intrinsics& k, const LensParams& p) {
  const std::string where = where_of(k.model);
  double r_max = 0;
  auto check = [&](double px, double py) {
    const double a = (px - k.cx()) / k.fx(), b = (py - k.cy()) / k.fy();
    float xf = 0, yf = 0;
    scl_lens_undistort(&p, static_cast<float>(a), static_cast<float>(b), &xf, &yf);
    const double x = xf, y = yf;
    const Distorted d = distort(k, x, y);
    const double residual = std::max(std::abs(d.x - a) * k.fx(), std::abs(d.y - b) * k.fy());
    const double det = d.j11 * d.j22 - d.j12 * d.j12;
    if (!std::isfinite(x) || !std::isfinite(y) || !(residual < kMaxResidualPx) || !(det > 0) ||
        !(d.j11 + d.j22 > 0))
      throw Error("Brown-Conrady distortion (k1 " + num(k.k1) + ", k2 " + num(k.k2) + ", k3 " + num(k.k3) +
                      ", p1 " + num(k.p1) + ", p2 " + num(k.p2) +
                      ") cannot be inverted at image point (" + num(px) + ", " + num(py) +
                      "): the mapping folds or the inversion does not converge (residual " + num(residual) +
                      " px)",
                  where);
    r_max = std::max(r_max, std::hypot(x, y));
  };
  const uint32_t w = k.width, h = k.height;
  for (uint32_t u = 0; u <= w; ++u) {
    check(u, 0);
    check(u, h);
  }
  for (uint32_t v = 0; v <= h; ++v) {
    check(0, v);
    check(w, v);
  }
  constexpr int kGrid = 64;
  for (int j = 0; j <= kGrid; ++j)
    for (int i = 0; i <= kGrid; ++i) check(double(w) * i / kGrid, double(h) * j / kGrid);
  constexpr int kSteps = 4096;
  for (int i = 0; i <= kSteps; ++i) {
    const double r = r_max * i / kSteps, r2 = r * r;
    const double radial = 1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    const double slope = 1 + r2 * (3 * k.k1 + r2 * (5 * k.k2 + r2 * 7 * k.k3));  // d(r R) / dr
    if (!(radial > 0 && slope > 0))
      throw Error("Brown-Conrady radial distortion (k1 " + num(k.k1) + ", k2 " + num(k.k2) + ", k3 " +
                      num(k.k3) + ") folds at undistorted radius " + num(r) +
                      " inside the image: not a valid lens for this FOV",
                  where);
  }
}

struct Built {
  Intrinsics k;
  LensParams p;
};

Built build(const LensConfig& c, uint32_t w, uint32_t h) {
  const int m = static_cast<int>(c.model);
  if (m < 0 || m >= static_cast<int>(SCL_LENS_MODEL_COUNT))
    throw Error("unknown lens model " + std::to_string(m), "lens");
  const std::string where = where_of(c.model);
  if (w == 0 || h == 0)
    throw Error("image size must be at least 1 x 1 px, got " + std::to_string(w) + " x " + std::to_string(h), where);
  if (w > kMaxSize || h > kMaxSize)
    throw Error("image size " + std::to_string(w) + " x " + std::to_string(h) + " exceeds " +
                    std::to_string(kMaxSize) + " px",
                where);
  if (!(std::isfinite(c.hfov) && c.hfov > 0)) throw Error("horizontal FOV must be > 0 rad, got " + num(c.hfov), where);
  for (double v : {c.k1, c.k2, c.k3, c.p1, c.p2})
    if (!std::isfinite(v)) throw Error("distortion coefficients must be finite", where);
  const bool has_distortion = c.k1 != 0 || c.k2 != 0 || c.k3 != 0 || c.p1 != 0 || c.p2 != 0;
  if (has_distortion && c.model != LensModel::BrownConrady)
    throw Error("distortion coefficients k1, k2, k3, p1, p2 apply to the brown_conrady lens only", where);

  Built b{};
  Intrinsics& k = b.k;
  LensParams& p = b.p;
  k.model = c.model;
  k.width = w;
  k.height = h;
  k.hfov = c.hfov;
  // |corner - centre| / (w/2): the image corner's radius in half-widths.
  const double corner = std::hypot(1.0, double(h) / w);
  double f = 0;
  switch (c.model) {
    case LensModel::Pinhole:
    case LensModel::BrownConrady:
    case LensModel::FovLens: {
      if (!(c.hfov < kPi)) throw Error("horizontal FOV must be in (0, pi) rad, got " + num(c.hfov), where);
      const double t = std::tan(0.5 * c.hfov);
      f = 0.5 * w / t;
      if (c.model == LensModel::FovLens) {
        const double rho = t * corner;  // eq. 3.2's r1 tan(omega) at the corners
        if (!(rho < 0.5 * kPi - kFovMargin))
          throw Error("the FOV lens (eq. 3.2) is undefined over this image: r1 tan(omega) reaches " + num(rho) +
                          " at the corners, it must stay below pi/2 (use hfov below " +
                          num(2 * std::atan((0.5 * kPi - kFovMargin) / corner)) + " rad at this aspect)",
                      where);
        k.omega = 0.5 * c.hfov;
        k.fov_s = std::tan(t) / t;
      }
      break;
    }
    case LensModel::Equidistant: {
      if (!(c.hfov < 2 * kPi)) throw Error("horizontal FOV must be in (0, 2 pi) rad, got " + num(c.hfov), where);
      if (!(0.5 * c.hfov * corner <= kPi))
        throw Error("the image corners would look more than pi rad off the axis (" + num(0.5 * c.hfov * corner) +
                        "): reduce the FOV",
                    where);
      f = w / c.hfov;
      break;
    }
  }
  k.K(0, 0) = k.K(1, 1) = f;
  k.K(0, 2) = 0.5 * w;
  k.K(1, 2) = 0.5 * h;
  k.k1 = c.k1;
  k.k2 = c.k2;
  k.k3 = c.k3;
  k.p1 = c.p1;
  k.p2 = c.p2;

  p.model = static_cast<uint>(m);
  p.width = w;
  p.height = h;
  p.fx = p.fy = static_cast<float>(f);
  p.cx = 0.5f * static_cast<float>(w);
  p.cy = 0.5f * static_cast<float>(h);
  p.k1 = static_cast<float>(c.k1);
  p.k2 = static_cast<float>(c.k2);
  p.k3 = static_cast<float>(c.k3);
  p.p1 = static_cast<float>(c.p1);
  p.p2 = static_cast<float>(c.p2);
  p.fov_inv_s = c.model == LensModel::FovLens ? static_cast<float>(1.0 / k.fov_s) : 1.0f;
  if (c.model == LensModel::BrownConrady) check_brown_conrady(k, p);
  return b;
}

}  // namespace

std::string_view lens_model_name(LensModel model) {
  switch (model) {
    case LensModel::Pinhole: return "pinhole";
    case LensModel::FovLens: return "fov";
    case LensModel::BrownConrady: return "brown_conrady";
    case LensModel::Equidistant: return "equidistant";
  }
  return "unknown";
}

LensModel lens_model_from_name(std::string_view name) {
  for (LensModel m : {LensModel::Pinhole, LensModel::FovLens, LensModel::BrownConrady, LensModel::Equidistant})
    if (name == lens_model_name(m)) return m;
  throw Error("unknown lens model '" + std::string(name) + "' (pinhole, fov, brown_conrady, equidistant)", "lens");
}

Eigen::Matrix<double, 5, 1> Intrinsics::opencv_distortion() const {
  Eigen::Matrix<double, 5, 1> d;
  d << k1, k2, p1, p2, k3;
  return d;
}

LensParams make_lens(const LensConfig& config, uint32_t width, uint32_t height) {
  return build(config, width, height).p;
}

Intrinsics intrinsics(const LensConfig& config, uint32_t width, uint32_t height) {
  return build(config, width, height).k;
}

Eigen::Vector2d project(const Intrinsics& k, const Eigen::Vector3d& q) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Optical convention: a right, b down, x forward.
  const double x = q.x(), a0 = -q.y(), b0 = -q.z();
  if (k.model == LensModel::Equidistant) {
    const double n = std::hypot(a0, b0);
    if (n == 0) return x > 0 ? Eigen::Vector2d(k.cx(), k.cy()) : Eigen::Vector2d(nan, nan);
    const double theta = std::atan2(n, x);
    return {k.cx() + k.fx() * theta * a0 / n, k.cy() + k.fy() * theta * b0 / n};
  }
  if (!(x > 0)) return {nan, nan};
  double a = a0 / x, b = b0 / x;
  switch (k.model) {
    case LensModel::Pinhole: break;
    case LensModel::FovLens: {
      // tan(theta) = tan(rho) / s  =>  rho = atan(s tan(theta)).
      const double t = std::hypot(a, b);
      if (t > 0) {
        const double scale = std::atan(k.fov_s * t) / t;
        a *= scale;
        b *= scale;
      }
      break;
    }
    case LensModel::BrownConrady: {
      const Distorted d = distort(k, a, b);
      a = d.x;
      b = d.y;
      break;
    }
    default: throw Error("unknown lens model " + std::to_string(static_cast<int>(k.model)), "lens");
  }
  return {k.cx() + k.fx() * a, k.cy() + k.fy() * b};
}

Eigen::Vector3d ray_direction(const LensParams& lens, double px, double py) {
  const LensDir d = scl_lens_direction(&lens, static_cast<float>(px), static_cast<float>(py));
  return {d.x, d.y, d.z};
}

}  // namespace sensorcl
