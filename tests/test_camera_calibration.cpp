// Camera calibration in and out (sensors/lens.hpp, sensors/camera_info.hpp):
// every rendered pixel's ray, recovered from the depth of three known
// planes, projected through OpenCV's projectPoints formulas (written here
// independently, double precision) lands on that pixel's centre; hfov is
// the edge-to-edge FOV it is documented to be; camera_info.yaml reads back;
// the optical-frame conventions of docs/conventions.md (Camera).
#include <doctest/doctest.h>

#include <algorithm>

#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "sensorcl/sensors/camera_info.hpp"
#include "sensorcl/sensors/depth_camera.hpp"
#include "tests/camera_support.hpp"
#include "tests/process.hpp"

using namespace sensorcl;

namespace {

constexpr double kPi = 3.14159265358979323846;

// --- OpenCV's projection, written out (cv::projectPoints, cv::fisheye) ------

// The pixel (OpenCV convention: pixel (0, 0)'s centre at (0, 0)) of the
// optical-frame point X (x right, y down, z forward) under `info`.
Eigen::Vector2d opencv_project(const CameraInfo& info, const Eigen::Vector3d& X) {
  const double fx = info.K(0, 0), fy = info.K(1, 1), cx = info.K(0, 2), cy = info.K(1, 2);
  const double x = X.x() / X.z(), y = X.y() / X.z();
  const std::vector<double>& D = info.D;
  double xd = x, yd = y;
  if (info.distortion_model == "plumb_bob") {  // cv::projectPoints, D = k1 k2 p1 p2 k3
    const double k1 = D[0], k2 = D[1], p1 = D[2], p2 = D[3], k3 = D[4];
    const double r2 = x * x + y * y;
    const double radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  } else if (info.distortion_model == "equidistant") {  // cv::fisheye::projectPoints, D = k1..k4
    const double r = std::hypot(x, y), theta = std::atan(r), t2 = theta * theta;
    const double theta_d = theta * (1 + D[0] * t2 + D[1] * t2 * t2 + D[2] * t2 * t2 * t2 + D[3] * t2 * t2 * t2 * t2);
    const double scale = r > 0 ? theta_d / r : 1.0;
    xd = x * scale;
    yd = y * scale;
  } else if (info.distortion_model == "fov") {  // Devernay-Faugeras: r_d = atan(2 r_u tan(W/2)) / W
    const double w = D[0], r = std::hypot(x, y);
    const double scale = r > 0 ? std::atan(2 * r * std::tan(0.5 * w)) / (w * r) : 2 * std::tan(0.5 * w) / w;
    xd = x * scale;
    yd = y * scale;
  } else {
    FAIL("unknown distortion model " << info.distortion_model);
  }
  return {fx * xd + cx, fy * yd + cy};
}

// --- Rendering against known planes ------------------------------------------

// A wall whose camera-facing face is the plane n . p = distance (n unit,
// pointing away from the origin): a thin, wide box rotated onto n.
Scene wall_scene(const Eigen::Vector3d& n, double distance) {
  Scene scene;
  const float half_thickness = 0.25f;
  const MeshId wall = scene.add_mesh(make_box({half_thickness, 60.0f, 60.0f}), "wall");
  Eigen::Affine3f pose = Eigen::Affine3f::Identity();
  pose.translate((n * (distance + half_thickness)).cast<float>());
  pose.rotate(Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitX(), n.cast<float>()));
  scene.add_instance(wall, pose);
  return scene;
}

// Frame 0 of `sensor` at the world origin over `scene`; the named channel.
Channel render_channel(const Scene& scene, const std::shared_ptr<RayTracedSensor>& sensor, const char* name) {
  World world;
  (void)world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices(), {.seed = 1});
  manager.add_sensor(sensor);
  world.step(0.01);
  manager.update();
  manager.flush();
  auto frame = sensor->output().pop();
  REQUIRE(frame.has_value());
  const Channel* c = frame->find(name);
  REQUIRE(c != nullptr);
  return *c;
}

using SensorFactory = std::function<std::shared_ptr<RayTracedSensor>()>;

struct PixelCheck {
  double worst_px = 0;  // largest |OpenCV projection - pixel centre|
  size_t checked = 0, pixels = 0;
};

// Renders the three walls n_i . p = c (the origin is the camera), recovers
// each pixel's unit ray r from the depths t_i (n_i . r = c / t_i), turns it
// into the optical frame with optical_to_sensor_matrix() and projects it
// through OpenCV's model of camera_info(). Pixels whose ray meets a wall
// at a grazing angle (n . r < 0.25) or misses one are skipped.
PixelCheck check_pixels(const SensorFactory& make, const CameraInfo& info, const char* channel_name) {
  const double c = 3.0;
  const Eigen::Vector3d normals[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d(1, 0.35, 0).normalized(),
                                      Eigen::Vector3d(1, 0, -0.35).normalized()};
  Channel depth[3];
  for (int i = 0; i < 3; ++i) depth[i] = render_channel(wall_scene(normals[i], c), make(), channel_name);
  Eigen::Matrix3d N;
  for (int i = 0; i < 3; ++i) N.row(i) = normals[i].transpose();
  const Eigen::Matrix3d N_inv = N.inverse();
  const Eigen::Matrix3d sensor_to_optical = optical_to_sensor_matrix().transpose();
  PixelCheck out;
  out.pixels = size_t(info.width) * info.height;
  REQUIRE(depth[0].width == info.width);
  REQUIRE(depth[0].height == info.height);
  for (uint32_t v = 0; v < info.height; ++v)
    for (uint32_t u = 0; u < info.width; ++u) {
      Eigen::Vector3d b;
      bool usable = true;
      for (int i = 0; i < 3; ++i) {
        const double t = depth[i].at(u, v);
        usable = usable && std::isfinite(t) && c / t > 0.25;
        b[i] = c / t;
      }
      if (!usable) continue;
      const Eigen::Vector3d ray = N_inv * b;
      const Eigen::Vector2d uv = opencv_project(info, sensor_to_optical * ray);
      out.worst_px = std::max(out.worst_px, (uv - Eigen::Vector2d(u, v)).norm());
      ++out.checked;
    }
  return out;
}

std::shared_ptr<RayTracedSensor> camera(uint32_t w, uint32_t h, const LensConfig& lens) {
  CameraParams p;
  p.width = w;
  p.height = h;
  p.lens = lens;
  return std::make_shared<Camera>("cam", Mount{}, SensorTiming{.rate = 10}, p);
}

std::shared_ptr<RayTracedSensor> depth_camera(uint32_t w, uint32_t h, std::optional<LensConfig> lens, double hfov) {
  DepthCameraParams p{w, h, hfov, 200.0};
  p.lens = lens;
  return std::make_shared<DepthCamera>("depth", Mount{}, SensorTiming{.rate = 10}, p);
}

double off_axis(const Eigen::Vector3d& d) { return std::atan2(std::hypot(d.y(), d.z()), d.x()); }

// The FOV lens.hpp defines: the off-axis angles of the rays through the
// continuous points (0, cy) and (w, cy), summed. cy in the device's
// continuous coordinates is camera_info's cy + 0.5.
double edge_fov(const LensConfig& cfg, uint32_t w, uint32_t h) {
  const LensParams p = make_lens(cfg, w, h);
  const double cy = camera_info(intrinsics(cfg, w, h)).K(1, 2) + 0.5;
  return off_axis(ray_direction(p, 0.0, cy)) + off_axis(ray_direction(p, w, cy));
}

// --- A tiny reader of the ROS camera_calibration YAML ---------------------------

// key -> scalar text, and "block.data" -> the numbers of a matrix block.
struct Yaml {
  std::map<std::string, std::string> scalars;
  std::map<std::string, std::vector<double>> data;
  std::map<std::string, int> rows, cols;
};

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(' '), b = s.find_last_not_of(' ');
  return a == std::string::npos ? "" : s.substr(a, b - a + 1);
}

Yaml parse_yaml(const std::string& text) {
  Yaml y;
  std::istringstream in(text);
  std::string line, block;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '%' || line == "---") continue;
    const size_t colon = line.find(':');
    REQUIRE(colon != std::string::npos);
    const bool nested = line.rfind("  ", 0) == 0;
    const std::string key = trim(line.substr(0, colon)), value = trim(line.substr(colon + 1));
    if (!nested) {
      block = key;
      if (!value.empty()) y.scalars[key] = value;
      continue;
    }
    if (key == "rows") y.rows[block] = std::stoi(value);
    if (key == "cols") y.cols[block] = std::stoi(value);
    if (key == "data") {
      REQUIRE(value.front() == '[');
      REQUIRE(value.back() == ']');
      std::istringstream list(value.substr(1, value.size() - 2));
      std::string item;
      while (std::getline(list, item, ',')) y.data[block].push_back(std::stod(item));
    }
  }
  return y;
}

const LensConfig kPlumbBob = lens_from_calibration("plumb_bob", {.fx = 80.0, .fy = 74.5, .cx = 44.3, .cy = 34.6},
                                                   {-0.21, 0.045, 0.0012, -0.0009, -0.004});
const LensConfig kFisheye = lens_from_calibration("equidistant", {.fx = 44.0, .fy = 45.5, .cx = 49.2, .cy = 30.8},
                                                  {0.03, -0.006, 0.0015, -0.0003});

}  // namespace

TEST_CASE("camera calibration: every rendered pixel's ray projects through OpenCV's model onto its centre") {
  struct Case {
    std::string name;
    uint32_t w, h;
    LensConfig lens;
  };
  const Case cases[] = {
      {"calibrated plumb_bob (fx != fy, off-centre, distorted)", 96, 64, kPlumbBob},
      {"calibrated equidistant (k1..k4)", 96, 64, kFisheye},
      {"calibrated pinhole", 80, 60, lens_from_calibration("plumb_bob", {.fx = 70, .fy = 66, .cx = 41.5, .cy = 27.25}, {})},
      {"hfov pinhole", 80, 60, {.model = LensModel::Pinhole, .hfov = 1.3}},
      {"hfov FOV lens", 96, 54, {.model = LensModel::FovLens, .hfov = 1.408}},
      {"hfov Brown-Conrady", 96, 64, {.model = LensModel::BrownConrady, .hfov = 1.3, .k1 = -0.3, .k2 = 0.08, .p1 = 5e-4, .p2 = -4e-4}},
      {"hfov equidistant", 96, 64, {.model = LensModel::Equidistant, .hfov = 2.2, .k1 = 0.02, .k2 = -0.004}},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    const auto make = [&] { return camera(c.w, c.h, c.lens); };
    const CameraInfo info = std::static_pointer_cast<Camera>(make())->camera_info();
    const PixelCheck r = check_pixels(make, info, "depth");
    MESSAGE(c.name << ": " << r.checked << " of " << r.pixels << " pixels, worst " << r.worst_px << " px");
    CHECK(r.checked > r.pixels / 3);
    CHECK(r.worst_px < 0.05);
  }
  // The depth camera: its default pinhole and a calibrated lens.
  for (const std::optional<LensConfig>& lens : {std::optional<LensConfig>{}, std::optional<LensConfig>{kPlumbBob}}) {
    CAPTURE(lens.has_value());
    const auto make = [&] { return depth_camera(96, 64, lens, 1.4); };
    const CameraInfo info = std::static_pointer_cast<DepthCamera>(make())->camera_info();
    const PixelCheck r = check_pixels(make, info, "range");
    CHECK(r.checked > r.pixels / 2);
    CHECK(r.worst_px < 0.05);
  }
}

TEST_CASE("camera calibration: the check tells half a pixel and a wrong model apart") {
  // The same render against a K shifted by the continuous-vs-OpenCV half
  // pixel, and against plumb_bob without its coefficients, must fail.
  const auto make = [&] { return camera(96, 64, kPlumbBob); };
  CameraInfo info = std::static_pointer_cast<Camera>(make())->camera_info();
  CameraInfo shifted = info;
  shifted.K(0, 2) += 0.5;
  CHECK(check_pixels(make, shifted, "depth").worst_px > 0.45);
  CameraInfo undistorted = info;
  undistorted.D.assign(5, 0.0);
  CHECK(check_pixels(make, undistorted, "depth").worst_px > 1.0);
}

TEST_CASE("camera calibration: hfov is the edge-to-edge FOV through the outer pixel edges, for every lens") {
  const uint32_t w = 160, h = 90;
  const LensConfig lenses[] = {
      {.model = LensModel::Pinhole, .hfov = 1.3},
      {.model = LensModel::FovLens, .hfov = 1.408},
      {.model = LensModel::BrownConrady, .hfov = 1.3, .k1 = -0.3, .k2 = 0.08},
      {.model = LensModel::BrownConrady, .hfov = 1.3, .k1 = -0.3, .k2 = 0.08, .p1 = 2e-3, .p2 = -3e-3},
      {.model = LensModel::BrownConrady, .hfov = 0.9, .k1 = 0.15},
      {.model = LensModel::Equidistant, .hfov = 3.4},
      {.model = LensModel::Equidistant, .hfov = 2.6, .k1 = 0.05, .k2 = -0.01, .k3 = 0.002, .k4 = -1e-4},
  };
  for (const LensConfig& cfg : lenses) {
    CAPTURE(lens_model_name(cfg.model));
    CAPTURE(cfg.hfov);
    CAPTURE(cfg.k1);
    CHECK(std::abs(edge_fov(cfg, w, h) - cfg.hfov) < 2e-5);
    CHECK(intrinsics(cfg, w, h).hfov == cfg.hfov);
  }
  // With the pinhole's fx = (w/2) / tan(hfov/2) (SensorCL 0.1) that
  // Brown-Conrady lens saw about 1.5 rad; now 1.3.
  const double f_pinhole = 0.5 * w / std::tan(0.65);
  const LensConfig old_way = lens_from_calibration("plumb_bob", {f_pinhole, f_pinhole, 0.5 * w - 0.5, 0.5 * h - 0.5},
                                                   {-0.3, 0.08, 0, 0, 0});
  CHECK(edge_fov(old_way, w, h) > 1.45);
  CHECK(intrinsics(old_way, w, h).hfov == doctest::Approx(edge_fov(old_way, w, h)).epsilon(1e-9));
  // A calibrated lens reports the FOV it has.
  CHECK(intrinsics(kPlumbBob, 96, 64).hfov == doctest::Approx(edge_fov(kPlumbBob, 96, 64)).epsilon(1e-9));
}

TEST_CASE("camera calibration: camera_info() is K, D, R, P in the OpenCV / ROS pixel-centre convention") {
  // hfov: the principal point is the image centre, ((w - 1) / 2, (h - 1) / 2).
  const CameraInfo pin = camera_info(intrinsics({.model = LensModel::Pinhole, .hfov = kPi / 2}, 640, 480));
  CHECK(pin.distortion_model == "plumb_bob");
  CHECK(pin.D == std::vector<double>(5, 0.0));
  CHECK(pin.K(0, 0) == doctest::Approx(320.0).epsilon(1e-12));
  CHECK(pin.K(1, 1) == pin.K(0, 0));
  CHECK(pin.K(0, 2) == 319.5);
  CHECK(pin.K(1, 2) == 239.5);
  CHECK(pin.R == Eigen::Matrix3d::Identity());
  CHECK(pin.P.leftCols<3>() == pin.K);
  CHECK(pin.P.col(3) == Eigen::Vector3d::Zero());
  CHECK(pin.width == 640);
  CHECK(pin.height == 480);

  // A calibration comes back as given.
  const CameraInfo bc = camera_info(intrinsics(kPlumbBob, 96, 64));
  CHECK(bc.distortion_model == "plumb_bob");
  CHECK(bc.K(0, 0) == 80.0);
  CHECK(bc.K(1, 1) == 74.5);
  CHECK(bc.K(0, 2) == doctest::Approx(44.3).epsilon(1e-15));
  CHECK(bc.K(1, 2) == doctest::Approx(34.6).epsilon(1e-15));
  CHECK(bc.D == std::vector<double>{-0.21, 0.045, 0.0012, -0.0009, -0.004});
  const CameraInfo fish = camera_info(intrinsics(kFisheye, 96, 64));
  CHECK(fish.distortion_model == "equidistant");
  CHECK(fish.D == std::vector<double>{0.03, -0.006, 0.0015, -0.0003});
  // Round trip: the lens of a camera_info has the same camera_info.
  for (const CameraInfo& info : {bc, fish, pin}) {
    const CameraInfo again = camera_info(intrinsics(lens_from_camera_info(info), info.width, info.height));
    CHECK(again.distortion_model == info.distortion_model);
    CHECK((again.K - info.K).norm() < 1e-12);
    CHECK(again.D == info.D);
  }

  // The FOV lens as Devernay-Faugeras: D = [W], 2 tan(W/2) = s, fx' = fx W.
  const Intrinsics fov = intrinsics({.model = LensModel::FovLens, .hfov = 1.408}, 1920, 1080);
  const CameraInfo df = camera_info(fov);
  CHECK(df.distortion_model == "fov");
  REQUIRE(df.D.size() == 1);
  CHECK(2 * std::tan(0.5 * df.D[0]) == doctest::Approx(fov.fov_s).epsilon(1e-12));
  CHECK(df.K(0, 0) == doctest::Approx(fov.fx() * df.D[0]).epsilon(1e-12));
  CHECK(df.K(0, 2) == 959.5);
  CHECK_THROWS_AS(lens_from_camera_info(df), Error);

  // Both cameras give the same description for the same lens.
  DepthCameraParams dp{96, 64, 1.4, 100.0};
  dp.lens = kPlumbBob;
  const DepthCamera depth("d", Mount{}, SensorTiming{.rate = 10}, dp);
  const CameraInfo from_depth = depth.camera_info();
  CHECK(from_depth.K == bc.K);
  CHECK(from_depth.D == bc.D);
}

TEST_CASE("camera calibration: bad calibrations throw sensorcl::Error") {
  const Calibration good{.fx = 100, .fy = 100, .cx = 50, .cy = 40};
  CHECK_THROWS_AS(lens_from_calibration("rational_polynomial", good, {}), Error);
  CHECK_THROWS_AS(lens_from_calibration("plumb_bob", good, {0, 0, 0, 0, 0, 0}), Error);
  CHECK_THROWS_AS(lens_from_calibration("equidistant", good, {0, 0, 0, 0, 0}), Error);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const Calibration& k : {Calibration{0, 100, 50, 40}, Calibration{100, -1, 50, 40}, Calibration{nan, 100, 50, 40},
                               Calibration{100, 100, nan, 40}}) {
    CHECK_THROWS_AS(make_lens(lens_from_calibration("plumb_bob", k, {}), 100, 80), Error);
  }
  // The FOV lens is set by hfov only; tangential terms on the fisheye and
  // k4 on Brown-Conrady would be dropped silently.
  LensConfig fov{.model = LensModel::FovLens, .hfov = 1.0};
  fov.calibration = good;
  CHECK_THROWS_AS(make_lens(fov, 100, 80), Error);
  CHECK_THROWS_AS(make_lens({.model = LensModel::Equidistant, .hfov = 2.0, .p1 = 0.01}, 100, 80), Error);
  CHECK_THROWS_AS(make_lens({.model = LensModel::BrownConrady, .hfov = 1.0, .k4 = 0.01}, 100, 80), Error);
  // A fisheye whose distortion folds inside the image.
  CHECK_THROWS_AS(make_lens(lens_from_calibration("equidistant", {30, 30, 50, 40}, {-0.5, 0, 0, 0}), 100, 80), Error);
  // The depth camera checks its lens too.
  DepthCameraParams dp{100, 80, 1.0, 100.0};
  dp.lens = lens_from_calibration("plumb_bob", {0, 100, 50, 40}, {});
  CHECK_THROWS_AS(DepthCamera("d", Mount{}, SensorTiming{.rate = 10}, dp).validate(), Error);
}

TEST_CASE("camera calibration: camera_info.yaml is ROS camera_calibration YAML that reads back exactly") {
  test::TempDir dir("camera-info");
  const CameraInfo info = camera_info(intrinsics(kPlumbBob, 96, 64));
  write_camera_info(dir.path, info, "front \"left\"");
  std::ifstream in(dir / "camera_info.yaml");
  REQUIRE(in.good());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  CHECK(text.rfind("%YAML 1.0\n---\n", 0) == 0);  // a YAML header, for OpenCV's FileStorage
  const Yaml y = parse_yaml(text);
  CHECK(y.scalars.at("image_width") == "96");
  CHECK(y.scalars.at("image_height") == "64");
  CHECK(y.scalars.at("camera_name") == "\"front \\\"left\\\"\"");
  CHECK(y.scalars.at("distortion_model") == "plumb_bob");
  const struct {
    const char* key;
    int rows, cols;
  } blocks[] = {{"camera_matrix", 3, 3}, {"distortion_coefficients", 1, 5}, {"rectification_matrix", 3, 3},
                {"projection_matrix", 3, 4}};
  for (const auto& b : blocks) {
    CAPTURE(b.key);
    CHECK(y.rows.at(b.key) == b.rows);
    CHECK(y.cols.at(b.key) == b.cols);
    CHECK(y.data.at(b.key).size() == size_t(b.rows * b.cols));
  }
  // Row-major, 17 digits: bit-exact.
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      CHECK(y.data.at("camera_matrix")[size_t(3 * r + c)] == info.K(r, c));
      CHECK(y.data.at("rectification_matrix")[size_t(3 * r + c)] == info.R(r, c));
    }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) CHECK(y.data.at("projection_matrix")[size_t(4 * r + c)] == info.P(r, c));
  CHECK(y.data.at("distortion_coefficients") == info.D);
  CHECK_THROWS_AS(write_camera_info(dir / "missing" / "deeper", info, "x"), Error);

  // A real YAML parser too, where the system has one (PyYAML, as ROS's Python tools).
  if (test::run_process(dir, "/usr/bin/python3 -c 'import yaml'").code != 0) {
    MESSAGE("no /usr/bin/python3 with PyYAML: the independent parse is skipped");
    return;
  }
  const std::string script =
      "import yaml\n"
      "y = yaml.safe_load(open('camera_info.yaml'))\n"
      "print(y['image_width'], y['image_height'], y['distortion_model'], y['camera_name'])\n"
      "for k in ('camera_matrix', 'distortion_coefficients', 'rectification_matrix', 'projection_matrix'):\n"
      "    print(y[k]['rows'], y[k]['cols'], ' '.join(repr(float(v)) for v in y[k]['data']))\n";
  {
    std::ofstream py(dir / "read.py");
    py << script;
  }
  const test::ProcessResult r = test::run_process(dir, "/usr/bin/python3 read.py");
  REQUIRE(r.code == 0);
  const std::vector<std::string> lines = test::lines_of(r.out);
  REQUIRE(lines.size() == 5);
  CHECK(lines[0] == "96 64 plumb_bob front \"left\"");
  auto numbers = [](const std::string& line) {
    std::istringstream in(line);
    std::vector<double> v;
    for (double x; in >> x;) v.push_back(x);
    return v;
  };
  std::vector<double> K = {3, 3}, D = {1, 5}, R = {3, 3}, P = {3, 4};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) K.push_back(info.K(r, c)), R.push_back(info.R(r, c));
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) P.push_back(info.P(r, c));
  D.insert(D.end(), info.D.begin(), info.D.end());
  CHECK(numbers(lines[1]) == K);
  CHECK(numbers(lines[2]) == D);
  CHECK(numbers(lines[3]) == R);
  CHECK(numbers(lines[4]) == P);
}

TEST_CASE("camera calibration: WriteImages puts camera_info.yaml beside a camera's PNGs and a depth camera's EXRs") {
  test::TempDir dir("write-images");
  std::filesystem::create_directories(dir / "cam");
  std::filesystem::create_directories(dir / "depth");
  const Scene scene = wall_scene(Eigen::Vector3d::UnitX(), 4.0);

  CameraParams p;
  p.width = 48;
  p.height = 32;
  p.lens = kPlumbBob;
  p.ambient = {1, 1, 1};
  auto cam = std::make_shared<Camera>("cam", Mount{}, SensorTiming{.rate = 10}, p);
  cam->add_filter(std::make_shared<SrgbEncode>());
  cam->add_filter(std::make_shared<ToRgba8>());
  cam->add_filter(std::make_shared<WriteImages>(dir / "cam", cam->camera_info(), "cam"));
  const Channel rgba = render_channel(scene, cam, "rgba8");
  const Rgb8Image png = read_rgb8(dir / "cam" / "000000.png");
  CHECK(png.width == 48);
  CHECK(png.height == 32);
  const std::vector<uint8_t> bytes = rgba8_bytes(rgba);
  for (size_t i = 0; i < size_t(48) * 32; ++i)
    for (size_t k = 0; k < 3; ++k) REQUIRE(png.rgb[3 * i + k] == bytes[4 * i + k]);
  std::ifstream cam_yaml(dir / "cam" / "camera_info.yaml");
  const Yaml y = parse_yaml(std::string(std::istreambuf_iterator<char>(cam_yaml), std::istreambuf_iterator<char>()));
  CHECK(y.data.at("camera_matrix")[2] == cam->camera_info().K(0, 2));
  CHECK(y.scalars.at("distortion_model") == "plumb_bob");

  DepthCameraParams dp{40, 30, 1.2, 100.0};
  auto depth = std::make_shared<DepthCamera>("depth", Mount{}, SensorTiming{.rate = 10}, dp);
  depth->add_filter(std::make_shared<WriteImages>(dir / "depth", depth->camera_info(), "depth",
                                                  WriteImages::Format::Exr));
  const Channel range = render_channel(scene, depth, "range");
  const Channel written = read_exr(dir / "depth" / "000000.exr");
  CHECK(std::ranges::equal(written.floats(), range.floats()));
  std::ifstream depth_yaml(dir / "depth" / "camera_info.yaml");
  const Yaml yd = parse_yaml(std::string(std::istreambuf_iterator<char>(depth_yaml), std::istreambuf_iterator<char>()));
  CHECK(yd.scalars.at("image_width") == "40");
  CHECK(yd.data.at("camera_matrix")[2] == 19.5);

  // An image of another size than the calibration's is refused.
  WriteImages writer(dir.path, depth->camera_info(), "depth", WriteImages::Format::Exr);
  Frame small;
  small.channels.push_back(Channel{"range", 20, 15, 1, std::vector<float>(300, 1.0f)});
  CHECK_THROWS_AS(writer.apply(small, FilterContext{}), Error);
  CHECK(!std::filesystem::exists(dir / "camera_info.yaml"));
}

TEST_CASE("camera calibration: optical frame x right, y down, z forward; row 0 at the top") {
  // The rotation docs/conventions.md (Camera) states, as matrix and quaternion.
  const Eigen::Matrix3d R = optical_to_sensor_matrix();
  CHECK((optical_to_sensor().toRotationMatrix() - R).norm() < 1e-15);
  CHECK(R * Eigen::Vector3d::UnitX() == -Eigen::Vector3d::UnitY());  // optical right = sensor -y (y is left)
  CHECK(R * Eigen::Vector3d::UnitY() == -Eigen::Vector3d::UnitZ());  // optical down = sensor -z
  CHECK(R * Eigen::Vector3d::UnitZ() == Eigen::Vector3d::UnitX());   // optical forward = sensor x
  CHECK(R.determinant() == doctest::Approx(1.0));
  // ROS's camera_link -> camera_optical_frame: roll -pi/2, yaw -pi/2.
  const Eigen::Quaterniond ros = Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitX());
  CHECK(std::abs(std::abs(ros.dot(optical_to_sensor())) - 1) < 1e-12);

  // Rendered: a box up and to the right of the axis (sensor y < 0, z > 0)
  // shows up right of the centre and in the upper rows (row 0 is the top).
  Scene scene;
  scene.add_instance(scene.add_mesh(make_box({0.2f, 0.2f, 0.2f}), "box"), test::at(5.0f, -1.5f, 1.0f));
  CameraParams p;
  p.width = 64;
  p.height = 48;
  p.lens = {.model = LensModel::Pinhole, .hfov = 1.2};
  const Frame f = test::render(scene, p);
  const Channel& inst = test::channel(f, "instance");
  double su = 0, sv = 0, n = 0;
  for (uint32_t v = 0; v < inst.height; ++v)
    for (uint32_t u = 0; u < inst.width; ++u)
      if (inst.at<uint32_t>(u, v) != kNoId) su += u, sv += v, n += 1;
  REQUIRE(n > 0);
  CHECK(su / n > 40);
  CHECK(sv / n < 16);
  // Where OpenCV puts the box's centre (its front face's centre, x = 4.8).
  const Camera cam("c", Mount{}, SensorTiming{.rate = 10}, p);
  const Eigen::Vector2d uv = opencv_project(cam.camera_info(), R.transpose() * Eigen::Vector3d(4.8, -1.5, 1.0));
  CHECK(std::abs(su / n - uv.x()) < 1.0);
  CHECK(std::abs(sv / n - uv.y()) < 1.0);
}
