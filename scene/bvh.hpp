#pragma once
// Binned SAH BVH builder, host side. The result is flattened for the device:
// nodes in depth-first order with siblings adjacent (kernels/scene_types.h).
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "sensorcl/kernels/scene_types.h"

namespace sensorcl {

struct Aabb {
  Eigen::Vector3f lo{Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity())};
  Eigen::Vector3f hi{Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity())};
  void grow(const Eigen::Vector3f& p) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  void grow(const Aabb& b) { lo = lo.cwiseMin(b.lo); hi = hi.cwiseMax(b.hi); }
  bool empty() const { return (lo.array() > hi.array()).any(); }
  Eigen::Vector3f center() const { return 0.5f * (lo + hi); }
  float half_area() const {
    if (empty()) return 0.0f;
    const Eigen::Vector3f e = hi - lo;
    return e.x() * e.y() + e.y() * e.z() + e.z() * e.x();
  }
};

struct BvhBuildOptions {
  int bins = 16;
  int max_leaf_size = 8;        // a leaf never holds more
  float node_cost = 1.0f;       // SAH cost of one traversal step ...
  float primitive_cost = 1.0f;  // ... relative to one primitive test
};

struct BuiltBvh {
  std::vector<BvhNode> nodes;   // root at 0; empty when there are no primitives
  std::vector<uint32_t> order;  // leaf primitive slots -> input primitive index
};

BuiltBvh build_bvh(const std::vector<Aabb>& boxes, const BvhBuildOptions& options = {});

}  // namespace sensorcl
