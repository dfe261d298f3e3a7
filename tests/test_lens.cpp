// Lens models (kernels/lens.h, sensors/lens.hpp): the device's rays, read
// back through kernels/lens_probe.cl, against double-precision references
// written here independently of the shared code.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/kernels/lens.h"
#include "sensorcl/sensors/lens.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Directions of the lattice (x0 + step u, y0 + step v), u < nx, v < ny.
struct Rays {
  uint32_t nx = 0, ny = 0;
  std::vector<float> d;
  Eigen::Vector3d at(uint32_t u, uint32_t v) const {
    const size_t i = 3 * (size_t(v) * nx + u);
    return {d[i], d[i + 1], d[i + 2]};
  }
};

Rays probe(const LensParams& p, uint32_t nx, uint32_t ny, float x0, float y0, float step) {
  auto& dev = test::device();
  cl::Kernel k = dev.kernel("lens_probe.cl", "lens_probe");
  const size_t n = size_t(nx) * ny;
  cl::Buffer out(dev.context(), CL_MEM_WRITE_ONLY, 3 * n * sizeof(float));
  k.setArg(0, sizeof(p), &p);
  k.setArg(1, out);
  k.setArg(2, static_cast<cl_uint>(nx));
  k.setArg(3, static_cast<cl_uint>(ny));
  k.setArg(4, static_cast<cl_float>(x0));
  k.setArg(5, static_cast<cl_float>(y0));
  k.setArg(6, static_cast<cl_float>(step));
  dev.launch("lens probe", k, cl::NDRange(n));
  Rays r{nx, ny, std::vector<float>(3 * n)};
  dev.queue().enqueueReadBuffer(out, CL_TRUE, 0, r.d.size() * sizeof(float), r.d.data());
  return r;
}

Rays pixel_centres(const LensParams& p) { return probe(p, p.width, p.height, 0.5f, 0.5f, 1.0f); }

double angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}
double off_axis(const Eigen::Vector3d& d) { return angle(d, Eigen::Vector3d::UnitX()); }

// Report eq. 3.2 literally, in double: (x1, y1) is the undistorted image
// point in half-widths (x1 = -1 / +1 on the left / right edges), the ray is
// (1, -x2 tan w, -y2 tan w) in the sensor frame (x forward, y left, z up).
Eigen::Vector3d fov_eq32(double hfov, double w, double h, double px, double py) {
  const double omega = 0.5 * hfov;
  const double x1 = (px - 0.5 * w) / (0.5 * w), y1 = (py - 0.5 * h) / (0.5 * w);
  const double r1 = std::sqrt(x1 * x1 + y1 * y1);
  const double r2 = std::tan(r1 * std::tan(omega)) / std::tan(omega);
  const double s = std::tan(std::tan(omega)) / std::tan(omega);
  const double x2 = r1 > 0 ? x1 * r2 / (r1 * s) : 0.0;
  const double y2 = r1 > 0 ? y1 * r2 / (r1 * s) : 0.0;
  return Eigen::Vector3d(1.0, -x2 * std::tan(omega), -y2 * std::tan(omega)).normalized();
}

// Brown-Conrady forward model (OpenCV convention), double.
Eigen::Vector2d bc_distort(const LensConfig& c, double x, double y) {
  const double r2 = x * x + y * y;
  const double radial = 1 + c.k1 * r2 + c.k2 * r2 * r2 + c.k3 * r2 * r2 * r2;
  return {x * radial + 2 * c.p1 * x * y + c.p2 * (r2 + 2 * x * x),
          y * radial + c.p1 * (r2 + 2 * y * y) + 2 * c.p2 * x * y};
}

struct FovCase {
  uint32_t w, h;
  double hfov;
};

}  // namespace

TEST_CASE("lens: pinhole intrinsics are K with fx = (w/2) / tan(hfov/2)") {
  const Intrinsics k = intrinsics({.model = LensModel::Pinhole, .hfov = kPi / 3}, 1000, 600);
  CHECK(k.fx() == doctest::Approx(500.0 / std::tan(kPi / 6)).epsilon(1e-12));  // 866.025..., not 500 tan(30 deg)
  CHECK(k.fy() == doctest::Approx(k.fx()).epsilon(1e-15));
  CHECK(k.cx() == 500.0);
  CHECK(k.cy() == 300.0);
  CHECK(k.K(2, 2) == 1.0);
  CHECK(k.K(0, 1) == 0.0);
  CHECK(k.K(1, 0) == 0.0);
  CHECK(k.K(2, 0) == 0.0);
  CHECK(k.K(2, 1) == 0.0);

  const Intrinsics bc = intrinsics(
      {.model = LensModel::BrownConrady, .hfov = 1.2, .k1 = -0.2, .k2 = 0.03, .k3 = 0.001, .p1 = 1e-4, .p2 = -2e-4},
      1280, 720);
  CHECK(bc.fx() == doctest::Approx(640.0 / std::tan(0.6)).epsilon(1e-12));
  const Eigen::Matrix<double, 5, 1> d = bc.opencv_distortion();  // (k1, k2, p1, p2, k3)
  CHECK(d(0) == -0.2);
  CHECK(d(1) == 0.03);
  CHECK(d(2) == 1e-4);
  CHECK(d(3) == -2e-4);
  CHECK(d(4) == 0.001);

  const Intrinsics fov = intrinsics({.model = LensModel::FovLens, .hfov = 1.408}, 1920, 1080);
  CHECK(fov.fx() == doctest::Approx(960.0 / std::tan(0.704)).epsilon(1e-12));
  CHECK(fov.omega == doctest::Approx(0.704).epsilon(1e-15));
  CHECK(fov.fov_s == doctest::Approx(std::tan(std::tan(0.704)) / std::tan(0.704)).epsilon(1e-12));

  const Intrinsics fish = intrinsics({.model = LensModel::Equidistant, .hfov = 3.5}, 1000, 800);
  CHECK(fish.fx() == doctest::Approx(1000.0 / 3.5).epsilon(1e-12));
  CHECK(fish.cy() == 400.0);

  const LensParams p = make_lens({.model = LensModel::Pinhole, .hfov = kPi / 3}, 1000, 600);
  CHECK(p.model == SCL_LENS_PINHOLE);
  CHECK(p.width == 1000);
  CHECK(p.height == 600);
  CHECK(p.fx == static_cast<float>(k.fx()));
  CHECK(p.cx == 500.0f);
  CHECK(p.cy == 300.0f);
}

TEST_CASE("lens: pinhole - a known point projects to the predicted pixel and that pixel's ray hits it") {
  // 640 x 480, hfov 90 deg: f = 320 px. (10, -2.015625, 0.984375) in the
  // sensor frame: u = 320 + 320 * 2.015625 / 10 = 384.5, v = 240 - 320 * 0.0984375 = 208.5,
  // the centre of pixel (384, 208).
  const LensConfig cfg{.model = LensModel::Pinhole, .hfov = kPi / 2};
  const Intrinsics k = intrinsics(cfg, 640, 480);
  const LensParams p = make_lens(cfg, 640, 480);
  const Eigen::Vector3d point(10.0, -2.015625, 0.984375);
  const Eigen::Vector2d uv = project(k, point);
  CHECK(uv.x() == doctest::Approx(384.5).epsilon(1e-12));
  CHECK(uv.y() == doctest::Approx(208.5).epsilon(1e-12));

  const Rays rays = pixel_centres(p);
  CHECK(angle(rays.at(384, 208), point) < 1e-6);
  CHECK(angle(rays.at(385, 208), point) > 1e-3);  // the neighbour does not

  // Every pixel against the double-precision pinhole (the depth camera's rays).
  double worst = 0;
  for (uint32_t v = 0; v < p.height; ++v)
    for (uint32_t u = 0; u < p.width; ++u) {
      const Eigen::Vector3d ref(1.0, -(u + 0.5 - 320.0) / 320.0, -(v + 0.5 - 240.0) / 320.0);
      worst = std::max(worst, angle(rays.at(u, v), ref));
    }
  CHECK(worst < 1e-6);

  // Arbitrary points, sub-pixel: the ray at the projected point hits them.
  const LensConfig wide{.model = LensModel::Pinhole, .hfov = 1.9};
  const Intrinsics kw = intrinsics(wide, 1280, 720);
  const LensParams pw = make_lens(wide, 1280, 720);
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(7.3, 1.1, -0.4), Eigen::Vector3d(2.0, -2.2, 0.9),
                                  Eigen::Vector3d(30.0, 0.013, 0.007)}) {
    const Eigen::Vector2d at = project(kw, q);
    REQUIRE(at.x() > 0);
    REQUIRE(at.x() < 1280);
    REQUIRE(at.y() > 0);
    REQUIRE(at.y() < 720);
    const Rays one = probe(pw, 1, 1, static_cast<float>(at.x()), static_cast<float>(at.y()), 1.0f);
    // float image coordinates: 1e-4 px of rounding is ~1e-7 rad here.
    CHECK(angle(one.at(0, 0), q) < 1e-6);
  }
  CHECK(std::isnan(project(k, Eigen::Vector3d(-1.0, 0.0, 0.0)).x()));
}

TEST_CASE("lens: FOV lens (eq. 3.2) - the edge columns see exactly -+hfov/2 and every ray matches eq. 3.2") {
  // The report's ELP 2 MP camera (2.1 mm lens, FOV 1.408 rad, omega = 0.704)
  // first, then other sizes, aspects and FOVs.
  for (const FovCase c : {FovCase{1920, 1080, 1.408}, FovCase{640, 480, kPi / 2}, FovCase{1280, 720, 1.6},
                          FovCase{333, 201, 0.3}, FovCase{800, 800, 1.2}}) {
    CAPTURE(c.w);
    CAPTURE(c.h);
    CAPTURE(c.hfov);
    const LensConfig cfg{.model = LensModel::FovLens, .hfov = c.hfov};
    const LensParams p = make_lens(cfg, c.w, c.h);
    const Intrinsics k = intrinsics(cfg, c.w, c.h);
    CHECK(k.omega == doctest::Approx(0.5 * c.hfov).epsilon(1e-15));

    // Pixel edges px = 0 and px = width on the row through the principal point.
    const Rays edges = probe(p, 2, 1, 0.0f, 0.5f * c.h, static_cast<float>(c.w));
    const Eigen::Vector3d left = edges.at(0, 0), right = edges.at(1, 0);
    CHECK(std::abs(off_axis(left) - 0.5 * c.hfov) < 1e-5);
    CHECK(std::abs(off_axis(right) - 0.5 * c.hfov) < 1e-5);
    CHECK(left.y() > 0);  // y is left
    CHECK(right.y() < 0);
    CHECK(std::abs(left.z()) < 1e-7);
    CHECK(std::abs(angle(left, right) - c.hfov) < 2e-5);

    // Every pixel centre against eq. 3.2 in double.
    const Rays rays = pixel_centres(p);
    double worst = 0, worst_vs_pinhole = 0, worst_project = 0;
    const double f = 0.5 * c.w / std::tan(0.5 * c.hfov);
    for (uint32_t v = 0; v < c.h; ++v)
      for (uint32_t u = 0; u < c.w; ++u) {
        const double px = u + 0.5, py = v + 0.5;
        const Eigen::Vector3d d = rays.at(u, v);
        worst = std::max(worst, angle(d, fov_eq32(c.hfov, c.w, c.h, px, py)));
        const Eigen::Vector3d pin(1.0, -(px - 0.5 * c.w) / f, -(py - 0.5 * c.h) / f);
        worst_vs_pinhole = std::max(worst_vs_pinhole, angle(d, pin));
        if ((u % 7) == 0 && (v % 7) == 0)
          worst_project = std::max(worst_project, (project(k, d) - Eigen::Vector2d(px, py)).norm());
      }
    CHECK(worst < 1e-5);
    MESSAGE("max angular error vs eq. 3.2: " << worst << " rad; max deviation from the pinhole: "
                                               << worst_vs_pinhole << " rad");
    CHECK(worst_vs_pinhole > 1e-4);  // the distortion is really there
    CHECK(worst_project < 1e-2);     // host project() inverts the device's rays

    // Barrel: the corners see farther out than the pinhole's corners.
    const Rays corner = probe(p, 1, 1, 0.0f, 0.0f, 1.0f);
    const double pin_corner = std::atan(std::hypot(0.5 * c.w, 0.5 * c.h) / f);
    CHECK(off_axis(corner.at(0, 0)) > pin_corner);
  }
}

TEST_CASE("lens: FOV lens - the report's ELP set-up (2.1 mm lens, FOV 1.408 rad, omega = 0.704)") {
  const LensConfig cfg{.model = LensModel::FovLens, .hfov = 1.408};
  const Intrinsics k = intrinsics(cfg, 1920, 1080);
  const LensParams p = make_lens(cfg, 1920, 1080);
  CHECK(k.omega == doctest::Approx(0.704));
  // Hand values: tan(0.704) = 0.849149, s = tan(0.849149) / 0.849149 = 1.338259.
  CHECK(k.fov_s == doctest::Approx(1.338259).epsilon(1e-6));
  CHECK(p.fov_inv_s == doctest::Approx(0.747240).epsilon(1e-6));
  // Edge columns: 80.67 deg between them. The image corner: rho =
  // 0.849149 * hypot(1, 0.5625) = 0.974269, so it sees atan(tan(rho) / s) =
  // 0.833171 rad off the axis (the pinhole's corner: atan(rho) = 0.772366).
  const Rays edges = probe(p, 2, 1, 0.0f, 540.0f, 1920.0f);
  CHECK(std::abs(angle(edges.at(0, 0), edges.at(1, 0)) - 1.408) < 2e-5);
  const double rho = std::tan(0.704) * std::hypot(1.0, 0.5625);
  const Rays corner = probe(p, 1, 1, 1920.0f, 1080.0f, 1.0f);
  CHECK(std::abs(off_axis(corner.at(0, 0)) - std::atan(std::tan(rho) / k.fov_s)) < 1e-5);
  CHECK(std::abs(off_axis(corner.at(0, 0)) - 0.833171) < 1e-5);
  // The centre pixel is magnified by s relative to the pinhole: its angular
  // size is tan(w) / (960 s) rad instead of tan(w) / 960.
  const Rays centre = probe(p, 2, 1, 960.0f, 540.0f, 1.0f);
  CHECK(angle(centre.at(0, 0), centre.at(1, 0)) ==
        doctest::Approx(std::tan(0.704) / (960.0 * k.fov_s)).epsilon(1e-3));
}

TEST_CASE("lens: Brown-Conrady - re-distorting the device's rays gives back the pixel") {
  struct Case {
    uint32_t w, h;
    double hfov;
    LensConfig cfg;
  };
  // Realistic barrel (wide automotive camera, OpenCV calibration magnitudes)
  // and pincushion sets.
  const Case cases[] = {
      {1280, 720, 1.22, {.model = LensModel::BrownConrady, .k1 = -0.28, .k2 = 0.07, .k3 = -0.004, .p1 = 4e-4, .p2 = -3e-4}},
      {1920, 1080, 1.408, {.model = LensModel::BrownConrady, .k1 = -0.32, .k2 = 0.11, .k3 = -0.015, .p1 = -6e-4, .p2 = 2e-4}},
      {640, 480, 0.9, {.model = LensModel::BrownConrady, .k1 = 0.12, .k2 = 0.03, .k3 = 0.0, .p1 = -2e-4, .p2 = 1e-4}},
  };
  for (Case c : cases) {
    c.cfg.hfov = c.hfov;
    CAPTURE(c.w);
    CAPTURE(c.cfg.k1);
    const LensParams p = make_lens(c.cfg, c.w, c.h);
    const double f = 0.5 * c.w / std::tan(0.5 * c.hfov);
    CHECK(p.fx == static_cast<float>(f));
    const Intrinsics k = intrinsics(c.cfg, c.w, c.h);
    const Rays rays = pixel_centres(p);
    double worst = 0, worst_project = 0, worst_distortion = 0;
    for (uint32_t v = 0; v < c.h; ++v)
      for (uint32_t u = 0; u < c.w; ++u) {
        const Eigen::Vector3d d = rays.at(u, v);
        const double x = -d.y() / d.x(), y = -d.z() / d.x();  // undistorted normalised, optical
        const Eigen::Vector2d xd = bc_distort(c.cfg, x, y);
        const Eigen::Vector2d px(0.5 * c.w + f * xd.x(), 0.5 * c.h + f * xd.y());
        worst = std::max(worst, (px - Eigen::Vector2d(u + 0.5, v + 0.5)).norm());
        worst_distortion = std::max(worst_distortion, (f * Eigen::Vector2d(x - xd.x(), y - xd.y())).norm());
        if ((u % 5) == 0 && (v % 5) == 0)
          worst_project = std::max(worst_project, (project(k, d) - Eigen::Vector2d(u + 0.5, v + 0.5)).norm());
      }
    MESSAGE("max re-distortion error " << worst << " px; distortion up to " << worst_distortion << " px");
    CHECK(worst < 1e-3);
    CHECK(worst_project < 1e-3);
    CHECK(worst_distortion > 5.0);  // the lens really distorts
  }

  // Zero coefficients: the pinhole's rays.
  const LensParams bc = make_lens({.model = LensModel::BrownConrady, .hfov = 1.1}, 320, 240);
  const LensParams pin = make_lens({.model = LensModel::Pinhole, .hfov = 1.1}, 320, 240);
  const Rays a = pixel_centres(bc), b = pixel_centres(pin);
  double worst = 0;
  for (uint32_t v = 0; v < 240; ++v)
    for (uint32_t u = 0; u < 320; ++u) worst = std::max(worst, angle(a.at(u, v), b.at(u, v)));
  CHECK(worst < 1e-7);
}

TEST_CASE("lens: equidistant fisheye - theta is proportional to the pixel radius") {
  for (const FovCase c : {FovCase{800, 600, 200.0 * kPi / 180.0}, FovCase{1280, 720, kPi / 2},
                          FovCase{640, 640, 3.0}}) {
    CAPTURE(c.hfov);
    const LensConfig cfg{.model = LensModel::Equidistant, .hfov = c.hfov};
    const LensParams p = make_lens(cfg, c.w, c.h);
    const Intrinsics k = intrinsics(cfg, c.w, c.h);
    const double f = c.w / c.hfov;  // px per radian
    const Rays edges = probe(p, 2, 1, 0.0f, 0.5f * c.h, static_cast<float>(c.w));
    CHECK(std::abs(off_axis(edges.at(0, 0)) - 0.5 * c.hfov) < 1e-5);
    CHECK(std::abs(off_axis(edges.at(1, 0)) - 0.5 * c.hfov) < 1e-5);
    CHECK(edges.at(0, 0).y() > 0);

    const Rays rays = pixel_centres(p);
    double worst_theta = 0, worst_dir = 0, worst_project = 0;
    for (uint32_t v = 0; v < c.h; ++v)
      for (uint32_t u = 0; u < c.w; ++u) {
        const double a = u + 0.5 - 0.5 * c.w, b = v + 0.5 - 0.5 * c.h, r = std::hypot(a, b);
        const double theta = r / f;
        const Eigen::Vector3d d = rays.at(u, v);
        worst_theta = std::max(worst_theta, std::abs(off_axis(d) - theta));
        const Eigen::Vector3d ref(std::cos(theta), -std::sin(theta) * a / r, -std::sin(theta) * b / r);
        worst_dir = std::max(worst_dir, angle(d, ref));
        if ((u % 9) == 0 && (v % 9) == 0)
          worst_project = std::max(worst_project, (project(k, d) - Eigen::Vector2d(u + 0.5, v + 0.5)).norm());
      }
    CHECK(worst_theta < 1e-5);
    CHECK(worst_dir < 1e-5);
    CHECK(worst_project < 1e-2);
  }
}

TEST_CASE("lens: the host ray_direction runs the same function as the device") {
  const LensConfig cfgs[] = {
      {.model = LensModel::Pinhole, .hfov = 1.3},
      {.model = LensModel::FovLens, .hfov = 1.408},
      {.model = LensModel::BrownConrady, .hfov = 1.2, .k1 = -0.25, .k2 = 0.05, .p1 = 1e-4, .p2 = 1e-4},
      {.model = LensModel::Equidistant, .hfov = 3.4},
  };
  for (const LensConfig& cfg : cfgs) {
    CAPTURE(lens_model_name(cfg.model));
    const LensParams p = make_lens(cfg, 320, 200);
    const Rays rays = pixel_centres(p);
    double worst = 0;
    for (uint32_t v = 0; v < 200; ++v)
      for (uint32_t u = 0; u < 320; ++u)
        worst = std::max(worst, angle(rays.at(u, v), ray_direction(p, u + 0.5, v + 0.5)));
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("lens: bad input throws sensorcl::Error") {
  auto bad = [](LensConfig c, uint32_t w = 640, uint32_t h = 480) {
    CHECK_THROWS_AS(make_lens(c, w, h), Error);
    CHECK_THROWS_AS(intrinsics(c, w, h), Error);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (LensModel m : {LensModel::Pinhole, LensModel::FovLens, LensModel::BrownConrady, LensModel::Equidistant}) {
    CAPTURE(lens_model_name(m));
    bad({.model = m, .hfov = 0.0});
    bad({.model = m, .hfov = -0.5});
    bad({.model = m, .hfov = nan});
    bad({.model = m, .hfov = std::numeric_limits<double>::infinity()});
    bad({.model = m, .hfov = 1.0}, 0, 480);
    bad({.model = m, .hfov = 1.0}, 640, 0);
    bad({.model = m, .hfov = 1.0}, 100000, 480);
    CHECK_NOTHROW(make_lens({.model = m, .hfov = 1.0}, 640, 480));
  }
  // FOV >= 180 deg for the pinhole (and the models built on it).
  bad({.model = LensModel::Pinhole, .hfov = kPi});
  bad({.model = LensModel::Pinhole, .hfov = 3.5});
  bad({.model = LensModel::BrownConrady, .hfov = kPi});
  CHECK_NOTHROW(make_lens({.model = LensModel::Pinhole, .hfov = 3.1}, 640, 480));
  // Unknown lens.
  bad({.model = static_cast<LensModel>(7), .hfov = 1.0});
  bad({.model = static_cast<LensModel>(-1), .hfov = 1.0});
  CHECK_THROWS_AS(lens_model_from_name("fisheye"), Error);
  CHECK(lens_model_from_name("fov") == LensModel::FovLens);
  CHECK(lens_model_from_name("brown_conrady") == LensModel::BrownConrady);
  // FOV lens: r1 tan(w) reaches pi/2 inside the image (eq. 3.2 undefined).
  bad({.model = LensModel::FovLens, .hfov = 2.1});  // tan(w) > pi/2 even on the edges
  bad({.model = LensModel::FovLens, .hfov = 1.8});  // 4:3 corners: 1.26 * 1.25 > pi/2
  CHECK_NOTHROW(make_lens({.model = LensModel::FovLens, .hfov = 1.8}, 640, 80));  // wide strip: fine
  // Fisheye: at most 2 pi, corners at most pi off the axis.
  bad({.model = LensModel::Equidistant, .hfov = 2 * kPi});
  bad({.model = LensModel::Equidistant, .hfov = 5.5});  // corners 2.75 * 1.25 > pi
  CHECK_NOTHROW(make_lens({.model = LensModel::Equidistant, .hfov = 4.0}, 640, 480));
  // Impossible distortion: the radial profile folds before the corners.
  bad({.model = LensModel::BrownConrady, .hfov = kPi / 2, .k1 = -0.5});
  bad({.model = LensModel::BrownConrady, .hfov = kPi / 2, .k1 = -0.3, .k2 = 0.1, .k3 = -0.02}, 1280, 720);
  bad({.model = LensModel::BrownConrady, .hfov = 1.0, .k1 = nan});
  bad({.model = LensModel::BrownConrady, .hfov = 1.0, .p1 = 2.0});
  // Coefficients on a lens that ignores them would be silently dropped.
  bad({.model = LensModel::Pinhole, .hfov = 1.0, .k1 = -0.1});
  bad({.model = LensModel::FovLens, .hfov = 1.0, .p2 = 0.01});
  // The messages say which lens and why.
  auto message = [](LensConfig c, uint32_t w, uint32_t h) -> std::string {
    try {
      make_lens(c, w, h);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  const std::string fov = message({.model = LensModel::FovLens, .hfov = 1.8}, 640, 480);
  CHECK(fov.find("lens 'fov'") != std::string::npos);
  CHECK(fov.find("pi/2") != std::string::npos);
  for (const LensConfig& c : {LensConfig{.model = LensModel::BrownConrady, .hfov = kPi / 2, .k1 = -0.5},
                              LensConfig{.model = LensModel::BrownConrady, .hfov = 1.0, .p1 = 2.0}}) {
    const std::string bc = message(c, 640, 480);
    CAPTURE(bc);
    CHECK(bc.find("lens 'brown_conrady'") != std::string::npos);
    CHECK((bc.find("folds") != std::string::npos || bc.find("cannot be inverted") != std::string::npos));
  }
}
