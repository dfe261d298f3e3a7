// Lens validation and intrinsics (sensors/lens.hpp): turns a LensConfig
// (hfov or a calibration) into the device's LensParams and the user's
// Intrinsics; every ray and projection is kernels/lens.h's.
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

struct Built {
  Intrinsics k;
  LensParams p;
};

// The ray of continuous image point (px, py): kernels/lens.h, as the device.
Eigen::Vector3d ray_at(const LensParams& p, double px, double py) {
  const LensDir d = scl_lens_direction(&p, static_cast<float>(px), static_cast<float>(py));
  return {d.x, d.y, d.z};
}

double off_axis(const Eigen::Vector3d& d) { return std::atan2(std::hypot(d.y(), d.z()), d.x()); }

// The field of view lens.hpp defines: the off-axis angles of the rays
// through (0, cy) and (w, cy), summed.
double edge_to_edge_fov(const LensParams& p) {
  return off_axis(ray_at(p, 0.0, p.cy)) + off_axis(ray_at(p, p.width, p.cy));
}

std::string coefficients(const LensConfig& c) {
  return "k1 " + num(c.k1) + ", k2 " + num(c.k2) + ", k3 " + num(c.k3) + ", p1 " + num(c.p1) + ", p2 " + num(c.p2) +
         ", k4 " + num(c.k4);
}

// The device's Newton inversion, run here on the border of the image
// (every pixel edge) and an interior grid: it must converge, land where the
// distortion is locally invertible (positive-definite-like Jacobian), and
// the radial profile must not fold anywhere up to the largest undistorted
// radius the image needs.
void check_brown_conrady(const LensConfig& c, const LensParams& p) {
  const std::string where = where_of(c.model);
  double r_max = 0;
  auto check = [&](double px, double py) {
    const float a = static_cast<float>((px - p.cx) / p.fx), b = static_cast<float>((py - p.cy) / p.fy);
    float x = 0, y = 0, xd = 0, yd = 0, j11 = 0, j12 = 0, j22 = 0;
    scl_lens_undistort(&p, a, b, &x, &y);
    scl_lens_brown_conrady(&p, x, y, &xd, &yd, &j11, &j12, &j22);
    const double residual = std::max(std::abs(double(xd) - a) * p.fx, std::abs(double(yd) - b) * p.fy);
    const double det = double(j11) * j22 - double(j12) * j12;
    if (!std::isfinite(x) || !std::isfinite(y) || !(residual < kMaxResidualPx) || !(det > 0) || !(j11 + j22 > 0))
      throw Error("Brown-Conrady distortion (" + coefficients(c) + ") cannot be inverted at image point (" + num(px) +
                      ", " + num(py) + "): the mapping folds or the inversion does not converge (residual " +
                      num(residual) + " px)",
                  where);
    r_max = std::max(r_max, std::hypot(double(x), double(y)));
  };
  const uint32_t w = p.width, h = p.height;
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
    const double radial = 1 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
    const double slope = 1 + r2 * (3 * c.k1 + r2 * (5 * c.k2 + r2 * 7 * c.k3));  // d(r R) / dr
    if (!(radial > 0 && slope > 0))
      throw Error("Brown-Conrady radial distortion (" + coefficients(c) + ") folds at undistorted radius " + num(r) +
                      " inside the image: not a valid lens for this FOV",
                  where);
  }
}

// The largest theta_d (normalised radius) of the image: at a corner.
double largest_radius(const LensParams& p) {
  double r = 0;
  for (double px : {0.0, double(p.width)})
    for (double py : {0.0, double(p.height)}) r = std::max(r, std::hypot((px - p.cx) / p.fx, (py - p.cy) / p.fy));
  return r;
}

// The fisheye's theta_d(theta) must increase up to the corners, which look
// at most pi off the axis.
void check_equidistant(const LensConfig& c, const LensParams& p) {
  const std::string where = where_of(c.model);
  const double corner = largest_radius(p);
  constexpr int kSteps = 4096;
  const double theta_end = kPi;
  double theta_corner = -1;
  for (int i = 0; i <= kSteps && theta_corner < 0; ++i) {
    const double t = theta_end * i / kSteps, t2 = t * t;
    const double theta_d = t * (1 + t2 * (c.k1 + t2 * (c.k2 + t2 * (c.k3 + t2 * c.k4))));
    const double slope = 1 + t2 * (3 * c.k1 + t2 * (5 * c.k2 + t2 * (7 * c.k3 + t2 * 9 * c.k4)));
    if (!(slope > 0))
      throw Error("equidistant distortion (" + coefficients(c) + ") folds at " + num(t) +
                      " rad off the axis, inside the image",
                  where);
    if (theta_d >= corner) theta_corner = t;
  }
  if (theta_corner < 0)
    throw Error("the image corners would look more than pi rad off the axis (normalised radius " + num(corner) +
                    "): reduce the FOV",
                where);
}

// Brown-Conrady from hfov: the fx whose edge rays sum to hfov. Radial
// terms alone give fx = (w/2) / (t R(t^2)), t = tan(hfov/2), exactly; the
// tangential ones move the edges a little, so secant steps from there.
double brown_conrady_fx(const LensConfig& c, LensParams p) {
  const std::string where = where_of(c.model);
  const double t = std::tan(0.5 * c.hfov), t2 = t * t;
  const double radial = 1 + t2 * (c.k1 + t2 * (c.k2 + t2 * c.k3));
  const double slope = 1 + t2 * (3 * c.k1 + t2 * (5 * c.k2 + t2 * 7 * c.k3));  // d(r R) / dr at t
  if (!(radial > 0 && slope > 0))
    throw Error("Brown-Conrady radial distortion (" + coefficients(c) + ") folds before the image edge at hfov " +
                    num(c.hfov) + " rad",
                where);
  auto excess = [&](double fx) {
    p.fx = p.fy = static_cast<float>(fx);
    return edge_to_edge_fov(p) - c.hfov;
  };
  double f0 = 0.5 * p.width / (t * radial), f1 = f0 * (1 + 1e-3);
  double e0 = excess(f0), e1 = excess(f1);
  for (int i = 0; i < 20 && std::abs(e1) > 1e-7 && e1 != e0; ++i) {
    const double f2 = f1 - e1 * (f1 - f0) / (e1 - e0);
    f0 = f1, e0 = e1;
    f1 = f2, e1 = excess(f1);
  }
  if (!(std::isfinite(f1) && f1 > 0 && std::abs(e1) < 1e-5))
    throw Error("Brown-Conrady distortion (" + coefficients(c) + ") cannot be inverted at the image edges for hfov " +
                    num(c.hfov) + " rad",
                where);
  return f1;
}

void check_size(const LensConfig& c, uint32_t w, uint32_t h) {
  const std::string where = where_of(c.model);
  if (w == 0 || h == 0)
    throw Error("image size must be at least 1 x 1 px, got " + std::to_string(w) + " x " + std::to_string(h), where);
  if (w > kMaxSize || h > kMaxSize)
    throw Error("image size " + std::to_string(w) + " x " + std::to_string(h) + " exceeds " +
                    std::to_string(kMaxSize) + " px",
                where);
}

void check_coefficients(const LensConfig& c) {
  const std::string where = where_of(c.model);
  for (double v : {c.k1, c.k2, c.k3, c.p1, c.p2, c.k4})
    if (!std::isfinite(v)) throw Error("distortion coefficients must be finite", where);
  const bool radial = c.k1 != 0 || c.k2 != 0 || c.k3 != 0;
  const bool tangential = c.p1 != 0 || c.p2 != 0;
  if ((radial || tangential) && c.model != LensModel::BrownConrady && c.model != LensModel::Equidistant)
    throw Error("distortion coefficients apply to the brown_conrady and equidistant lenses only", where);
  if (tangential && c.model == LensModel::Equidistant)
    throw Error("the equidistant lens has no tangential coefficients p1, p2 (k1..k4 only)", where);
  if (c.k4 != 0 && c.model != LensModel::Equidistant)
    throw Error("k4 applies to the equidistant lens only", where);
}

void check_hfov(const LensConfig& c, uint32_t w, uint32_t h) {
  const std::string where = where_of(c.model);
  if (!(std::isfinite(c.hfov) && c.hfov > 0)) throw Error("horizontal FOV must be > 0 rad, got " + num(c.hfov), where);
  const double limit = c.model == LensModel::Equidistant ? 2 * kPi : kPi;
  if (!(c.hfov < limit))
    throw Error("horizontal FOV must be in (0, " + std::string(limit > kPi ? "2 pi" : "pi") + ") rad, got " +
                    num(c.hfov),
                where);
  if (c.model == LensModel::FovLens) {
    const double corner = std::hypot(1.0, double(h) / w);  // |corner - centre| / (w/2)
    const double rho = std::tan(0.5 * c.hfov) * corner;     // eq. 3.2's r1 tan(omega) at the corners
    if (!(rho < 0.5 * kPi - kFovMargin))
      throw Error("the FOV lens (eq. 3.2) is undefined over this image: r1 tan(omega) reaches " + num(rho) +
                      " at the corners, it must stay below pi/2 (use hfov below " +
                      num(2 * std::atan((0.5 * kPi - kFovMargin) / corner)) + " rad at this aspect)",
                  where);
  }
}

void check_calibration(const LensConfig& c) {
  const std::string where = where_of(c.model);
  const Calibration& k = *c.calibration;
  if (c.model == LensModel::FovLens)
    throw Error("the FOV lens is set by hfov, not by a calibration (camera_info() exports it)", where);
  if (!(std::isfinite(k.fx) && k.fx > 0 && std::isfinite(k.fy) && k.fy > 0))
    throw Error("calibration fx, fy must be finite and > 0 px, got " + num(k.fx) + ", " + num(k.fy), where);
  if (!std::isfinite(k.cx) || !std::isfinite(k.cy))
    throw Error("calibration cx, cy must be finite, got " + num(k.cx) + ", " + num(k.cy), where);
}

// The focal length (px) hfov gives with square pixels and a centred
// principal point (lens.hpp, "What hfov means").
double focal_from_hfov(const LensConfig& c, const LensParams& p) {
  const double half = 0.5 * p.width;
  switch (c.model) {
    case LensModel::Pinhole:
    case LensModel::FovLens: return half / std::tan(0.5 * c.hfov);
    case LensModel::BrownConrady: return brown_conrady_fx(c, p);
    case LensModel::Equidistant: {
      const double t = 0.5 * c.hfov, t2 = t * t;
      const double theta_d = t * (1 + t2 * (c.k1 + t2 * (c.k2 + t2 * (c.k3 + t2 * c.k4))));
      if (!(theta_d > 0))
        throw Error("equidistant distortion (" + coefficients(c) + ") folds before the image edge", where_of(c.model));
      return half / theta_d;
    }
  }
  return 0;
}

// The device record; *focal: the double focal length in hfov mode.
LensParams device_record(const LensConfig& c, uint32_t w, uint32_t h, double* focal) {
  LensParams p{};
  p.model = static_cast<uint>(c.model);
  p.width = w;
  p.height = h;
  p.k1 = static_cast<float>(c.k1);
  p.k2 = static_cast<float>(c.k2);
  p.k3 = static_cast<float>(c.k3);
  p.p1 = static_cast<float>(c.p1);
  p.p2 = static_cast<float>(c.p2);
  p.k4 = static_cast<float>(c.k4);
  p.fov_inv_s = 1.0f;
  if (c.calibration) {
    // OpenCV's pixel-centre convention to the device's continuous one.
    p.fx = static_cast<float>(c.calibration->fx);
    p.fy = static_cast<float>(c.calibration->fy);
    p.cx = static_cast<float>(c.calibration->cx + 0.5);
    p.cy = static_cast<float>(c.calibration->cy + 0.5);
    return p;
  }
  p.cx = 0.5f * static_cast<float>(w);
  p.cy = 0.5f * static_cast<float>(h);
  *focal = focal_from_hfov(c, p);
  p.fx = p.fy = static_cast<float>(*focal);
  if (c.model == LensModel::FovLens) {
    const double t = std::tan(0.5 * c.hfov);
    p.fov_inv_s = static_cast<float>(1.0 / (std::tan(t) / t));  // 1 / s
  }
  return p;
}

Built build(const LensConfig& c, uint32_t w, uint32_t h) {
  const int m = static_cast<int>(c.model);
  if (m < 0 || m >= static_cast<int>(SCL_LENS_MODEL_COUNT))
    throw Error("unknown lens model " + std::to_string(m), "lens");
  check_size(c, w, h);
  check_coefficients(c);
  if (c.calibration)
    check_calibration(c);
  else
    check_hfov(c, w, h);

  Built b{};
  double f = 0;
  b.p = device_record(c, w, h, &f);
  if (c.model == LensModel::BrownConrady) check_brown_conrady(c, b.p);
  if (c.model == LensModel::Equidistant) check_equidistant(c, b.p);
  Intrinsics& k = b.k;
  k.model = c.model;
  k.width = w;
  k.height = h;
  k.hfov = c.calibration ? edge_to_edge_fov(b.p) : c.hfov;
  // The double values the float record rounds.
  k.K(0, 0) = c.calibration ? c.calibration->fx : f;
  k.K(1, 1) = c.calibration ? c.calibration->fy : f;
  k.K(0, 2) = c.calibration ? c.calibration->cx + 0.5 : 0.5 * w;
  k.K(1, 2) = c.calibration ? c.calibration->cy + 0.5 : 0.5 * h;
  k.k1 = c.k1;
  k.k2 = c.k2;
  k.k3 = c.k3;
  k.p1 = c.p1;
  k.p2 = c.p2;
  k.k4 = c.k4;
  if (c.model == LensModel::FovLens) {
    k.omega = 0.5 * c.hfov;
    k.fov_s = std::tan(std::tan(k.omega)) / std::tan(k.omega);
  }
  k.device = b.p;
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

Eigen::Vector2d project(const LensParams& lens, const Eigen::Vector3d& q) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  float px = 0, py = 0;
  if (!scl_lens_project(&lens, static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z()), &px,
                        &py))
    return {nan, nan};
  return {px, py};
}

Eigen::Vector2d project(const Intrinsics& k, const Eigen::Vector3d& q) { return project(k.device, q); }

LensConfig lens_from_calibration(std::string_view distortion_model, const Calibration& k,
                                 const std::vector<double>& D) {
  const std::string where = "calibration '" + std::string(distortion_model) + "'";
  auto at = [&](size_t i) { return i < D.size() ? D[i] : 0.0; };
  LensConfig c;
  c.calibration = k;
  if (distortion_model == "plumb_bob") {
    if (D.size() > 5) throw Error("plumb_bob takes at most 5 coefficients (k1 k2 p1 p2 k3)", where);
    c.k1 = at(0), c.k2 = at(1), c.p1 = at(2), c.p2 = at(3), c.k3 = at(4);
    const bool distorted = c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0;
    c.model = distorted ? LensModel::BrownConrady : LensModel::Pinhole;
    return c;
  }
  if (distortion_model == "equidistant") {
    if (D.size() > 4) throw Error("equidistant takes at most 4 coefficients (k1 k2 k3 k4)", where);
    c.model = LensModel::Equidistant;
    c.k1 = at(0), c.k2 = at(1), c.k3 = at(2), c.k4 = at(3);
    return c;
  }
  throw Error("unsupported distortion model (plumb_bob, equidistant)", where);
}

Eigen::Vector3d ray_direction(const LensParams& lens, double px, double py) {
  const LensDir d = scl_lens_direction(&lens, static_cast<float>(px), static_cast<float>(py));
  return {d.x, d.y, d.z};
}

}  // namespace sensorcl
