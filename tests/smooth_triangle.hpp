#pragma once
// A triangle with vertex normals, and the normal a sensor should see on it:
// the reference for kernels/surface.h's interpolated normals.
#include <cmath>
#include <optional>

#include <Eigen/Core>

#include "sensorcl/scene/mesh.hpp"

namespace sensorcl::test {

// In the plane x = d, facing the origin (face normal -x). Its vertex normals
// tilt by `tilt` off the face normal in three directions 120 degrees apart.
struct SmoothTriangle {
  Mesh mesh;

  explicit SmoothTriangle(double d, double tilt) {
    const float x = static_cast<float>(d);
    mesh.positions = {{x, -8, -6}, {x, 0, 8}, {x, 8, -6}};
    mesh.triangles = {{0, 1, 2}};
    for (int k = 0; k < 3; ++k) {
      const double phi = 2.0 * M_PI * k / 3.0;
      mesh.normals.push_back(Eigen::Vector3d(-std::cos(tilt), std::sin(tilt) * std::cos(phi),
                                             std::sin(tilt) * std::sin(phi))
                                 .cast<float>());
    }
    mesh.materials[0].albedo = {1, 1, 1};
    mesh.materials[0].lidar_reflectance = 1;
  }

  // At point p of the plane: normalize(w n0 + u n1 + v n2) with (w, u, v) the
  // barycentrics of p; none when p is closer than `margin` to an edge.
  std::optional<Eigen::Vector3d> normal_at(const Eigen::Vector3d& p, double margin = 0.05) const {
    const Eigen::Vector2d a = vertex(0), e1 = vertex(1) - a, e2 = vertex(2) - a, q = Eigen::Vector2d(p.y(), p.z()) - a;
    Eigen::Matrix2d m;
    m << e1, e2;
    const Eigen::Vector2d uv = m.inverse() * q;
    const double u = uv.x(), v = uv.y(), w = 1 - u - v;
    if (u < margin || v < margin || w < margin) return std::nullopt;
    const auto n = [&](int k) { return mesh.normals[k].cast<double>(); };
    return (w * n(0) + u * n(1) + v * n(2)).normalized();
  }

private:
  Eigen::Vector2d vertex(int k) const { return mesh.positions[k].tail<2>().cast<double>(); }
};

}  // namespace sensorcl::test
