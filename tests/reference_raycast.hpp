#pragma once
// Brute-force closest-hit reference in double precision, for tests only:
// every triangle of every instance, transformed to world space.
#include <cmath>
#include <limits>
#include <vector>

#include "sensorcl/kernels/scene_types.h"
#include "sensorcl/scene/scene.hpp"

namespace sensorcl::test {

struct RefHit {
  double t = std::numeric_limits<double>::infinity();
  uint32_t instance = SCL_NO_HIT;
  uint32_t triangle = SCL_NO_HIT;
};

inline RefHit reference_cast(const Scene& scene, const Ray& ray) {
  using V = Eigen::Vector3d;
  const V o(ray.org[0], ray.org[1], ray.org[2]), d(ray.dir[0], ray.dir[1], ray.dir[2]);
  RefHit best;
  best.t = ray.tmax;
  for (InstanceId i = 0; i < scene.instance_count(); ++i) {
    const Instance& inst = scene.instance(i);
    const Mesh& m = scene.mesh(inst.mesh);
    const Eigen::Affine3d xf = inst.object_to_world.cast<double>();
    for (uint32_t f = 0; f < m.triangles.size(); ++f) {
      const V a = xf * m.positions[m.triangles[f][0]].cast<double>();
      const V b = xf * m.positions[m.triangles[f][1]].cast<double>();
      const V c = xf * m.positions[m.triangles[f][2]].cast<double>();
      // Moller-Trumbore, two-sided.
      const V e1 = b - a, e2 = c - a, p = d.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-300) continue;
      const V s = o - a;
      const double u = s.dot(p) / det;
      const V q = s.cross(e1);
      const double v = d.dot(q) / det;
      const double t = e2.dot(q) / det;
      if (u < 0 || v < 0 || u + v > 1 || t <= ray.tmin || t >= best.t) continue;
      best = {t, i, f};
    }
  }
  if (best.instance == SCL_NO_HIT) best.t = std::numeric_limits<double>::infinity();
  return best;
}

// How far the float caster's t may be from the exact one. Its triangle test
// works on origin-relative vertices: each coordinate carries a few roundings
// of size eps |v - o| (and instancing rounds the ray's origin, eps |o|), an
// error across the triangle's plane that a ray at angle theta to the normal
// turns into a distance error 1 / |cos theta| as large, in units of |d|.
// 64 roundings cover the transform, the edge functions and the division.
inline double distance_tolerance(const Scene& scene, const Ray& ray, const test::RefHit& ref) {
  using V = Eigen::Vector3d;
  const V o(ray.org[0], ray.org[1], ray.org[2]), d(ray.dir[0], ray.dir[1], ray.dir[2]);
  const Instance& inst = scene.instance(ref.instance);
  const Mesh& m = scene.mesh(inst.mesh);
  const Eigen::Affine3d xf = inst.object_to_world.cast<double>();
  V v[3];
  double reach = o.norm();
  for (int k = 0; k < 3; ++k) {
    v[k] = xf * m.positions[m.triangles[ref.triangle][k]].cast<double>();
    reach = std::max(reach, (v[k] - o).norm() + o.norm());
  }
  const double cos_theta = std::abs((v[1] - v[0]).cross(v[2] - v[0]).normalized().dot(d.normalized()));
  const double eps = std::numeric_limits<float>::epsilon() / 2;
  return 64 * eps * reach / (d.norm() * std::max(cos_theta, 1e-3));
}

}  // namespace sensorcl::test
