#pragma once
/* Camera lens models: configuration, validation, intrinsics and projection.
 *
 * The rays themselves are generated on the device by kernels/lens.h
 * (scl_lens_direction), the one ray-generation function of every camera
 * kind; make_lens() turns a LensConfig into the LensParams record that
 * function reads. The models and their formulas are documented there.
 *
 * | field  | unit | default | meaning                                                 |
 * |--------|------|---------|---------------------------------------------------------|
 * | model  |      | Pinhole | Pinhole, FovLens (report eq. 3.2), BrownConrady, Equidistant |
 * | hfov   | rad  | pi/2    | horizontal FOV, edge to edge of the image (see below)   |
 * | k1..k3 |      | 0       | Brown-Conrady radial coefficients                       |
 * | p1, p2 |      | 0       | Brown-Conrady tangential coefficients                   |
 *
 * Valid ranges (anything else throws sensorcl::Error):
 *   image       1 .. 32768 px each way
 *   Pinhole     0 < hfov < pi
 *   BrownConrady 0 < hfov < pi, finite coefficients whose distortion is
 *               invertible over the image (no fold; the device's Newton
 *               inversion converges at every pixel)
 *   FovLens     0 < hfov < pi and rho = |(a, b)| < pi/2 - 1e-3 at the image
 *               corners (rho = tan(hfov/2) * |corner - centre| / (w/2)); with
 *               16:9 that is hfov up to about 1.67 rad (96 deg)
 *   Equidistant 0 < hfov < 2 pi and the corner angle (hfov/2 times the
 *               corner-to-half-width ratio) at most pi
 *
 * The principal point is the image centre (w/2, h/2) and pixels are square
 * (fy = fx). The horizontal FOV is measured between the pixel edges px = 0
 * and px = width on the row through the principal point.
 *
 *   LensConfig cfg{.model = LensModel::FovLens, .hfov = 1.408};
 *   LensParams p = make_lens(cfg, 1920, 1080);   // pass by value to a kernel
 *   Intrinsics k = intrinsics(cfg, 1920, 1080);  // K, omega, s for users
 */
#include <cstdint>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "sensorcl/kernels/lens.h"

namespace sensorcl {

enum class LensModel { Pinhole, FovLens, BrownConrady, Equidistant };

// "pinhole", "fov", "brown_conrady", "equidistant".
std::string_view lens_model_name(LensModel model);
// The inverse of lens_model_name; an unknown name throws Error.
LensModel lens_model_from_name(std::string_view name);

struct LensConfig {
  LensModel model = LensModel::Pinhole;
  double hfov = 1.5707963267948966;
  double k1 = 0, k2 = 0, k3 = 0;  // Brown-Conrady radial
  double p1 = 0, p2 = 0;          // Brown-Conrady tangential
};

// What a user needs to undistort or reproject the camera's images.
struct Intrinsics {
  LensModel model = LensModel::Pinhole;
  uint32_t width = 0, height = 0;
  double hfov = 0;
  // K in the optical convention (z forward, x right, y down), pixel
  // coordinates with centres at +0.5: [fx 0 cx; 0 fy cy; 0 0 1].
  // Pinhole, FovLens, BrownConrady: fx = fy = (w/2) / tan(hfov/2).
  // Equidistant: fx = fy = f = w / hfov, px per radian (OpenCV's fisheye
  // model with zero coefficients).
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;  // BrownConrady (zero otherwise)
  double omega = 0;  // FovLens: omega = hfov/2 of eq. 3.2 (zero otherwise)
  double fov_s = 0;  // FovLens: s = tan(tan omega) / tan omega (zero otherwise)

  double fx() const { return K(0, 0); }
  double fy() const { return K(1, 1); }
  double cx() const { return K(0, 2); }
  double cy() const { return K(1, 2); }
  // OpenCV's distCoeffs order (k1, k2, p1, p2, k3).
  Eigen::Matrix<double, 5, 1> opencv_distortion() const;
};

// Validated lens record for the device. Throws Error (where = "lens") on
// input outside the ranges above.
LensParams make_lens(const LensConfig& config, uint32_t width, uint32_t height);
// The same validation; the double-precision description of the lens.
Intrinsics intrinsics(const LensConfig& config, uint32_t width, uint32_t height);

// Image point (px, py) (continuous, pixel centres at +0.5) of a point given
// in the sensor frame (x forward, y left, z up), in double precision: the
// inverse of the lens's ray function. Points the lens cannot see (behind
// the image plane for Pinhole/FovLens/BrownConrady, exactly backwards for
// Equidistant) give NaN. Points outside the image still project (outside
// [0, w] x [0, h]).
Eigen::Vector2d project(const Intrinsics& lens, const Eigen::Vector3d& point_in_sensor);

// The unit ray direction (sensor frame) of image point (px, py): the device
// function of kernels/lens.h run on the host (float precision, the same
// numbers a camera kernel gets up to last-bit differences of tan/sin/cos).
Eigen::Vector3d ray_direction(const LensParams& lens, double px, double py);

}  // namespace sensorcl
