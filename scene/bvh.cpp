#include "sensorcl/scene/bvh.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace sensorcl {
namespace {

struct Task {
  uint32_t node;
  uint32_t begin;
  uint32_t end;
  uint32_t depth;
};

// Past this depth splits are by count, so no input can make the tree deeper
// than about kSahDepthLimit + 32 (the kernels' traversal stack holds 96).
constexpr uint32_t kSahDepthLimit = 48;

struct Split {
  int axis = -1;
  int bin = 0;  // primitives with bin index < bin go left
  float cost = std::numeric_limits<float>::infinity();
};

class Builder {
public:
  Builder(const std::vector<Aabb>& boxes, const BvhBuildOptions& opt) : boxes_(boxes), opt_(opt) {
    centers_.reserve(boxes.size());
    for (const auto& b : boxes) centers_.push_back(b.center());
  }

  BuiltBvh build() {
    BuiltBvh out;
    if (boxes_.empty()) return out;
    out.order.resize(boxes_.size());
    for (uint32_t i = 0; i < out.order.size(); ++i) out.order[i] = i;
    out.nodes.reserve(2 * boxes_.size());
    out.nodes.push_back({});
    std::vector<Task> stack{{0, 0, static_cast<uint32_t>(boxes_.size()), 0}};
    while (!stack.empty()) {
      const Task t = stack.back();
      stack.pop_back();
      split_or_leaf(t, out, stack);
    }
    return out;
  }

private:
  Aabb bounds(const std::vector<uint32_t>& order, uint32_t b, uint32_t e, bool of_centers) const {
    Aabb box;
    for (uint32_t i = b; i < e; ++i) {
      if (of_centers) box.grow(centers_[order[i]]);
      else box.grow(boxes_[order[i]]);
    }
    return box;
  }

  int bin_of(const Eigen::Vector3f& c, int axis, const Aabb& cb) const {
    const float extent = cb.hi[axis] - cb.lo[axis];
    const int b = static_cast<int>(opt_.bins * (c[axis] - cb.lo[axis]) / extent);
    return std::clamp(b, 0, opt_.bins - 1);
  }

  // Evaluates the SAH at every bin boundary of every axis.
  Split best_split(const std::vector<uint32_t>& order, const Task& t, const Aabb& cb) const {
    Split best;
    const int nb = opt_.bins;
    for (int axis = 0; axis < 3; ++axis) {
      if (!(cb.hi[axis] > cb.lo[axis])) continue;
      std::vector<Aabb> bin_box(nb);
      std::vector<uint32_t> bin_count(nb, 0);
      for (uint32_t i = t.begin; i < t.end; ++i) {
        const int b = bin_of(centers_[order[i]], axis, cb);
        bin_box[b].grow(boxes_[order[i]]);
        bin_count[b]++;
      }
      std::vector<float> right_area(nb, 0.0f);
      std::vector<uint32_t> right_count(nb, 0);
      Aabb acc;
      uint32_t n = 0;
      for (int b = nb - 1; b > 0; --b) {
        acc.grow(bin_box[b]);
        n += bin_count[b];
        right_area[b] = acc.half_area();
        right_count[b] = n;
      }
      acc = Aabb{};
      n = 0;
      for (int b = 1; b < nb; ++b) {
        acc.grow(bin_box[b - 1]);
        n += bin_count[b - 1];
        if (n == 0 || right_count[b] == 0) continue;
        const float cost = acc.half_area() * n + right_area[b] * right_count[b];
        if (cost < best.cost) best = {axis, b, cost};
      }
    }
    return best;
  }

  void make_leaf(BvhNode& node, const Task& t) {
    node.first = static_cast<int>(t.begin);
    node.count = static_cast<int>(t.end - t.begin);
  }

  void split_or_leaf(const Task& t, BuiltBvh& out, std::vector<Task>& stack) {
    const Aabb box = bounds(out.order, t.begin, t.end, false);
    BvhNode& node = out.nodes[t.node];
    for (int k = 0; k < 3; ++k) {
      node.lo[k] = box.lo[k];
      node.hi[k] = box.hi[k];
    }
    const uint32_t count = t.end - t.begin;
    if (count <= 1) return make_leaf(node, t);

    const Aabb cb = bounds(out.order, t.begin, t.end, true);
    const Split s = t.depth < kSahDepthLimit ? best_split(out.order, t, cb) : Split{};
    const float leaf_cost = opt_.primitive_cost * static_cast<float>(count);
    const float split_cost =
        opt_.node_cost + opt_.primitive_cost * s.cost / std::max(box.half_area(), 1e-30f);
    const bool fits_leaf = count <= static_cast<uint32_t>(opt_.max_leaf_size);
    if (fits_leaf && (s.axis < 0 || leaf_cost <= split_cost)) return make_leaf(node, t);

    uint32_t mid;
    int axis = s.axis;
    auto first = out.order.begin() + t.begin, last = out.order.begin() + t.end;
    if (axis >= 0) {
      mid = static_cast<uint32_t>(
          std::partition(first, last, [&](uint32_t p) { return bin_of(centers_[p], axis, cb) < s.bin; }) -
          out.order.begin());
    } else {
      // All centroids coincide, or the depth limit is reached: split by count.
      axis = 0;
      mid = t.begin + count / 2;
    }
    const auto left = static_cast<uint32_t>(out.nodes.size());
    out.nodes.push_back({});
    out.nodes.push_back({});
    BvhNode& parent = out.nodes[t.node];  // re-fetch: push_back may reallocate
    parent.first = static_cast<int>(left);
    parent.count = -axis;
    stack.push_back({left + 1, mid, t.end, t.depth + 1});
    stack.push_back({left, t.begin, mid, t.depth + 1});
  }

  const std::vector<Aabb>& boxes_;
  BvhBuildOptions opt_;
  std::vector<Eigen::Vector3f> centers_;
};

}  // namespace

// The device's slab test computes lo * inv_dir - origin * inv_dir with a
// fused multiply-add: its rounding error, about one ulp of the origin's
// coordinates, is covered by padding each box by a few ulps of its own
// coordinates (sensors sit among the geometry they see).
void pad_boxes(std::vector<BvhNode>& nodes) {
  for (BvhNode& n : nodes) {
    float mag = 1.0f;
    for (int k = 0; k < 3; ++k) mag = std::max({mag, std::abs(n.lo[k]), std::abs(n.hi[k])});
    const float pad = 1e-6f * mag;
    for (int k = 0; k < 3; ++k) {
      n.lo[k] -= pad;
      n.hi[k] += pad;
    }
  }
}

BuiltBvh build_bvh(const std::vector<Aabb>& boxes, const BvhBuildOptions& options) {
  BuiltBvh bvh = Builder(boxes, options).build();
  pad_boxes(bvh.nodes);
  return bvh;
}

}  // namespace sensorcl
