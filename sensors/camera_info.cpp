// Camera calibration out (sensors/camera_info.hpp): CameraInfo from the
// lens's intrinsics, its ROS YAML, and the optical-frame rotation.
#include "sensorcl/sensors/camera_info.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

std::string number(double v) {
  char s[40];
  std::snprintf(s, sizeof s, "%.17g", v);
  return s;
}

// One "name:\n  rows: r\n  cols: c\n  data: [...]" block, row-major.
template <class M>
std::string matrix_block(const char* name, const M& m) {
  std::string s = std::string(name) + ":\n  rows: " + std::to_string(m.rows()) +
                  "\n  cols: " + std::to_string(m.cols()) + "\n  data: [";
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) s += (r || c ? ", " : "") + number(m(r, c));
  return s + "]\n";
}

// A double-quoted YAML scalar.
std::string quoted(std::string_view text) {
  std::string s = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') s += '\\';
    s += c;
  }
  return s + "\"";
}

// The Devernay-Faugeras parameter W of the FOV lens: 2 tan(W / 2) = s.
double fov_w(const Intrinsics& k) { return 2.0 * std::atan(0.5 * k.fov_s); }

}  // namespace

CameraInfo camera_info(const Intrinsics& k) {
  CameraInfo info;
  info.width = k.width;
  info.height = k.height;
  info.K = k.K;
  info.K(0, 2) -= 0.5;  // continuous -> OpenCV's pixel centres
  info.K(1, 2) -= 0.5;
  switch (k.model) {
    case LensModel::Pinhole:
    case LensModel::BrownConrady:
      info.distortion_model = "plumb_bob";
      info.D = {k.k1, k.k2, k.p1, k.p2, k.k3};
      break;
    case LensModel::Equidistant:
      info.distortion_model = "equidistant";
      info.D = {k.k1, k.k2, k.k3, k.k4};
      break;
    case LensModel::FovLens: {
      const double w = fov_w(k);
      info.distortion_model = "fov";
      info.D = {w};
      info.K(0, 0) *= w;
      info.K(1, 1) *= w;
      break;
    }
  }
  info.P.leftCols<3>() = info.K;
  return info;
}

LensConfig lens_from_camera_info(const CameraInfo& info) {
  const Calibration k{info.K(0, 0), info.K(1, 1), info.K(0, 2), info.K(1, 2)};
  return lens_from_calibration(info.distortion_model, k, info.D);
}

std::string camera_info_yaml(const CameraInfo& info, std::string_view camera_name) {
  Eigen::Matrix<double, 1, Eigen::Dynamic> d(1, info.D.size());
  for (size_t i = 0; i < info.D.size(); ++i) d(0, Eigen::Index(i)) = info.D[i];
  // A standard YAML 1.0 header: OpenCV's FileStorage reads the file as YAML by it ("%YAML:1.0",
  // OpenCV's own spelling, would stop PyYAML); ROS's parsers (yaml-cpp, PyYAML) accept it.
  std::string s = "%YAML 1.0\n---\n";
  s += "image_width: " + std::to_string(info.width) + "\n";
  s += "image_height: " + std::to_string(info.height) + "\n";
  s += "camera_name: " + quoted(camera_name) + "\n";
  s += matrix_block("camera_matrix", info.K);
  s += "distortion_model: " + info.distortion_model + "\n";
  s += matrix_block("distortion_coefficients", d);
  s += matrix_block("rectification_matrix", info.R);
  s += matrix_block("projection_matrix", info.P);
  return s;
}

void write_camera_info(const std::filesystem::path& dir, const CameraInfo& info, std::string_view camera_name) {
  const std::filesystem::path path = dir / "camera_info.yaml";
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << camera_info_yaml(info, camera_name);
  out.close();
  if (!out) throw Error("cannot write the camera calibration", path.string());
}

Eigen::Matrix3d optical_to_sensor_matrix() {
  Eigen::Matrix3d m;
  m << 0, 0, 1,  //
      -1, 0, 0,  //
      0, -1, 0;
  return m;
}

Eigen::Quaterniond optical_to_sensor() { return Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5); }

}  // namespace sensorcl
