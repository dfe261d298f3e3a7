#pragma once
/* Camera lens models: configuration, validation, intrinsics and projection.
 *
 * The rays themselves are generated on the device by kernels/lens.h
 * (scl_lens_direction), the one ray-generation function of every camera
 * kind; make_lens() turns a LensConfig into the LensParams record that
 * function reads. The models and their formulas are documented there, and
 * project() runs that header's inverse (scl_lens_project) on the host.
 *
 * | field       | unit | default | meaning                                                 |
 * |-------------|------|---------|---------------------------------------------------------|
 * | model       |      | Pinhole | Pinhole, FovLens (report eq. 3.2), BrownConrady, Equidistant |
 * | hfov        | rad  | pi/2    | horizontal FOV, edge to edge (see below); unused with a calibration |
 * | k1..k3      |      | 0       | Brown-Conrady radial, or equidistant k1..k3             |
 * | p1, p2      |      | 0       | Brown-Conrady tangential                                |
 * | k4          |      | 0       | equidistant k4                                          |
 * | calibration | px   | none    | fx, fy, cx, cy in the OpenCV / ROS convention           |
 *
 * Two ways to set the intrinsics:
 *   - hfov (no calibration): square pixels, principal point at the image
 *     centre, fx chosen so that the horizontal field of view edge to edge is
 *     hfov (below);
 *   - calibration {fx, fy, cx, cy} with OpenCV's / ROS's pixel-centre
 *     convention (pixel (0, 0)'s centre is at (0, 0), so the image centre is
 *     ((w - 1) / 2, (h - 1) / 2)), plus the coefficients: what an OpenCV or
 *     ROS calibration gives (lens_from_calibration() takes its D vector).
 *     Pinhole, BrownConrady (plumb_bob) and Equidistant; the FOV lens is set
 *     by hfov only.
 *
 * What hfov means, for every lens: the sum of the angles off the optical
 * axis of the rays through the outer pixel EDGES on the principal point's
 * row (continuous points (0, cy) and (w, cy), i.e. the left edge of column
 * 0 and the right edge of column w - 1). These two rays lie in the
 * horizontal plane for every lens except Brown-Conrady with p1, p2 != 0;
 * each is then hfov/2 off the axis, so hfov is also the angle between them
 * (up to pi). Per lens, fx = fy follows:
 *   Pinhole      fx = (w/2) / tan(hfov/2)
 *   FovLens      fx = (w/2) / tan(hfov/2), the edges by eq. 3.2's s
 *   BrownConrady fx solved so that the distorted lens's edge rays sum to
 *                hfov (not the pinhole's fx: with k1 = -0.3 that would
 *                widen a 1.3 rad setting to ~1.5 rad)
 *   Equidistant  fx = (w/2) / theta_d(hfov/2) (= w / hfov without coefficients)
 * Intrinsics::hfov reports that angle for calibrated lenses too. The
 * vertical and diagonal fields of view follow from the lens model.
 *
 * Valid ranges (anything else throws sensorcl::Error):
 *   image       1 .. 32768 px each way
 *   hfov        Pinhole, FovLens, BrownConrady: (0, pi); Equidistant: (0, 2 pi)
 *   calibration fx, fy > 0, cx, cy finite
 *   BrownConrady finite coefficients whose distortion is invertible over the
 *               image (no fold; the device's Newton inversion converges at
 *               every pixel)
 *   FovLens     rho = |(a, b)| < pi/2 - 1e-3 at the image corners
 *               (rho = tan(hfov/2) * |corner - centre| / (w/2)); with 16:9
 *               that is hfov up to about 1.67 rad (96 deg)
 *   Equidistant finite coefficients, theta_d(theta) increasing up to the
 *               corners, and the corners at most pi off the axis
 *
 *   LensConfig cfg{.model = LensModel::FovLens, .hfov = 1.408};
 *   LensParams p = make_lens(cfg, 1920, 1080);   // pass by value to a kernel
 *   Intrinsics k = intrinsics(cfg, 1920, 1080);  // K, omega, s for users
 *   LensConfig calibrated = lens_from_calibration("plumb_bob", {.fx = 1012.5, .fy = 1010.1, .cx = 955.2,
 *                                                 .cy = 541.7}, {-0.28, 0.07, 4e-4, -3e-4, -0.004});
 */
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/kernels/lens.h"

namespace sensorcl {

enum class LensModel { Pinhole, FovLens, BrownConrady, Equidistant };

// "pinhole", "fov", "brown_conrady", "equidistant".
SENSORCL_API std::string_view lens_model_name(LensModel model);
// The inverse of lens_model_name; an unknown name throws Error.
SENSORCL_API LensModel lens_model_from_name(std::string_view name);

// Intrinsics from a calibration, OpenCV / ROS pixel-centre convention:
// pixel (0, 0)'s centre is at (0, 0); px.
struct SENSORCL_API Calibration {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

struct SENSORCL_API LensConfig {
  LensModel model = LensModel::Pinhole;
  double hfov = 1.5707963267948966;
  double k1 = 0, k2 = 0, k3 = 0;  // Brown-Conrady radial, or equidistant k1..k3
  double p1 = 0, p2 = 0;          // Brown-Conrady tangential
  double k4 = 0;                  // equidistant k4
  std::optional<Calibration> calibration{};  // set: fx, fy, cx, cy from it, hfov unused
};

// A lens from an OpenCV / ROS calibration: distortion model "plumb_bob"
// (D = k1 k2 p1 p2 k3, or fewer, missing ones zero; all zero is the pinhole)
// or "equidistant" (D = k1 k2 k3 k4), and K's fx, fy, cx, cy. Other models
// or too many coefficients throw Error.
SENSORCL_API LensConfig lens_from_calibration(std::string_view distortion_model, const Calibration& k,
                                 const std::vector<double>& D);

// What a user needs to undistort or reproject the camera's images.
struct SENSORCL_API Intrinsics {
  LensModel model = LensModel::Pinhole;
  uint32_t width = 0, height = 0;
  double hfov = 0;  // edge to edge (above): the configured one, or the calibrated lens's
  // K in the optical convention (z forward, x right, y down), CONTINUOUS
  // pixel coordinates (pixel centres at +0.5, the device's): [fx 0 cx; 0 fy
  // cy; 0 0 1]. Not OpenCV's: its cx, cy are 0.5 px less (camera_info()
  // gives those). fx, fy per lens: see "What hfov means" above.
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;  // BrownConrady (p's zero otherwise)
  double k4 = 0;                                  // Equidistant (k1..k4; zero otherwise)
  double omega = 0;  // FovLens: omega = hfov/2 of eq. 3.2 (zero otherwise)
  double fov_s = 0;  // FovLens: s = tan(tan omega) / tan omega (zero otherwise)
  LensParams device{};  // the record make_lens() gives the kernels

  double fx() const { return K(0, 0); }
  double fy() const { return K(1, 1); }
  double cx() const { return K(0, 2); }
  double cy() const { return K(1, 2); }
  // OpenCV's distCoeffs order (k1, k2, p1, p2, k3).
  Eigen::Matrix<double, 5, 1> opencv_distortion() const;
};

// Validated lens record for the device. Throws Error (where = "lens") on
// input outside the ranges above.
SENSORCL_API LensParams make_lens(const LensConfig& config, uint32_t width, uint32_t height);
// The same validation; the double-precision description of the lens.
SENSORCL_API Intrinsics intrinsics(const LensConfig& config, uint32_t width, uint32_t height);

// Image point (px, py) (continuous, pixel centres at +0.5) of a point given
// in the sensor frame (x forward, y left, z up): kernels/lens.h's
// scl_lens_project, the inverse of the lens's ray function, in the device's
// float precision (about 1e-7 of fx). Points the lens cannot see (behind
// the image plane for Pinhole/FovLens/BrownConrady, exactly backwards for
// Equidistant) give NaN. Points outside the image still project (outside
// [0, w] x [0, h]).
SENSORCL_API Eigen::Vector2d project(const Intrinsics& lens, const Eigen::Vector3d& point_in_sensor);
SENSORCL_API Eigen::Vector2d project(const LensParams& lens, const Eigen::Vector3d& point_in_sensor);

// The unit ray direction (sensor frame) of image point (px, py): the device
// function of kernels/lens.h run on the host (float precision, the same
// numbers a camera kernel gets up to last-bit differences of tan/sin/cos).
SENSORCL_API Eigen::Vector3d ray_direction(const LensParams& lens, double px, double py);

}  // namespace sensorcl
