#pragma once
/* Camera calibration out: the OpenCV / ROS description of a lens
 * (sensor_msgs/CameraInfo) and its camera_calibration YAML file.
 *
 * Conventions (docs/conventions.md (Camera)):
 *   - pixel centres: pixel (0, 0)'s centre is at (0, 0) (OpenCV, ROS), so
 *     cx, cy here are the device's continuous ones (sensors/lens.hpp
 *     Intrinsics::K) minus 0.5;
 *   - the optical frame: x right, y down, z forward; a sensor-frame (x
 *     forward, y left, z up) point p is the optical point optical_to_sensor()^T p;
 *   - rows: row 0 of every image is the top one (v down), row-major.
 *
 * | lens         | distortion_model | D                    | K                          |
 * |--------------|------------------|----------------------|----------------------------|
 * | Pinhole      | plumb_bob        | 0 0 0 0 0            | fx fy cx cy                |
 * | BrownConrady | plumb_bob        | k1 k2 p1 p2 k3       | fx fy cx cy                |
 * | Equidistant  | equidistant      | k1 k2 k3 k4          | fx fy cx cy (OpenCV fisheye) |
 * | FovLens      | fov              | W                    | fx W, fy W, cx, cy         |
 *
 * The FOV lens (report eq. 3.2) has no ROS model. It is exactly Devernay and
 * Faugeras' FOV model r_d = atan(2 r_u tan(W / 2)) / W (r_u = |(X, Y)| / Z,
 * pixel = (cx, cy) + (fx', fy') r_d / r_u (X, Y) / Z), the "fov" model of
 * Kalibr, Basalt and ORB-SLAM, with W = 2 atan(s / 2), s = tan(tan w) / tan w
 * (w = hfov / 2) and fx' = fx W: the name "fov", D = [W].
 *
 * R is the identity and P = [K | 0] (a monocular camera).
 *
 *   const CameraInfo info = camera->camera_info();
 *   write_camera_info(dir, info, camera->name());   // dir/camera_info.yaml
 *   LensConfig again = lens_from_camera_info(info);  // plumb_bob, equidistant
 */
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/sensors/lens.hpp"

namespace sensorcl {

struct SENSORCL_API CameraInfo {
  uint32_t width = 0, height = 0;
  std::string distortion_model;  // "plumb_bob", "equidistant" or "fov" (above)
  std::vector<double> D;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
};

// The OpenCV / ROS description of a lens (table above).
SENSORCL_API CameraInfo camera_info(const Intrinsics& lens);

// The lens a plumb_bob or equidistant CameraInfo describes (the inverse of
// camera_info() for those); "fov" and others throw Error.
SENSORCL_API LensConfig lens_from_camera_info(const CameraInfo& info);

// The ROS camera_calibration YAML of `info` (image_width, image_height,
// camera_name, camera_matrix, distortion_model, distortion_coefficients,
// rectification_matrix, projection_matrix), numbers to 17 digits.
SENSORCL_API std::string camera_info_yaml(const CameraInfo& info, std::string_view camera_name);

// Writes (replaces) dir / "camera_info.yaml"; call once per image directory.
// Throws Error (where = the path) when it cannot be written.
SENSORCL_API void write_camera_info(const std::filesystem::path& dir, const CameraInfo& info, std::string_view camera_name);

// The rotation from the optical frame (x right, y down, z forward) to the
// sensor frame (x forward, y left, z up): columns are the optical axes in
// the sensor frame, [0 0 1; -1 0 0; 0 -1 0]; quaternion (w x y z) =
// (0.5, -0.5, 0.5, -0.5), ROS's camera_link -> camera_optical_frame.
SENSORCL_API Eigen::Matrix3d optical_to_sensor_matrix();
SENSORCL_API Eigen::Quaterniond optical_to_sensor();

}  // namespace sensorcl
