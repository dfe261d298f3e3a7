#include "sensorcl/scene/triangulate.hpp"

#include <cmath>
#include <cstdint>
#include <utility>

#include <Eigen/Geometry>

namespace sensorcl {
namespace {

struct Point {
  double x, y;
};

// Sign of the turn a -> b -> c: +1 left, -1 right, 0 collinear or too close to call.
// Shewchuk's orient2d error bound (ccwerrboundA, "Adaptive Precision Floating-Point
// Arithmetic and Fast Robust Geometric Predicates", 1997): beyond it the sign of the
// rounded determinant is the exact one. Inside it the answer is 0, which the ear test
// treats as "not an ear" and "blocks an ear", so doubt never admits a wrong triangle.
int orient(const Point& a, const Point& b, const Point& c) {
  const double left = (a.x - c.x) * (b.y - c.y);
  const double right = (a.y - c.y) * (b.x - c.x);
  const double det = left - right;
  constexpr double kErrorBound = (3.0 + 16.0 * 0x1p-53) * 0x1p-53;
  const double bound = kErrorBound * (std::abs(left) + std::abs(right));
  if (det > bound) return 1;
  if (det < -bound) return -1;
  return 0;
}

// Newell's normal: for a planar polygon twice its area times the unit normal, for a bent
// one the normal of the best-fit plane. Repeated and collinear corners add nothing.
Eigen::Vector3d newell_normal(const std::vector<Eigen::Vector3f>& positions, std::span<const uint32_t> corners) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < corners.size(); ++i) {
    const Eigen::Vector3d a = positions[corners[i]].cast<double>();
    const Eigen::Vector3d b = positions[corners[(i + 1) % corners.size()]].cast<double>();
    n += Eigen::Vector3d((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()),
                         (a.x() - b.x()) * (a.y() + b.y()));
  }
  return n;
}

// Coordinates in the best-fit plane, in a basis (u, v) with u x v along the normal, so the
// polygon turns anticlockwise (positive area). u is the axis after the normal's dominant one
// made orthogonal to the normal: for a polygon in a coordinate plane, u and v are axes and
// the coordinates are the file's floats, unrounded.
std::vector<Point> project(const std::vector<Eigen::Vector3f>& positions, std::span<const uint32_t> corners) {
  const Eigen::Vector3d n = newell_normal(positions, corners);
  Eigen::Index k = 0;
  n.cwiseAbs().maxCoeff(&k);
  const double length = n.norm();
  const Eigen::Vector3d normal = length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Unit(k);
  const Eigen::Vector3d axis = Eigen::Vector3d::Unit((k + 1) % 3);
  const Eigen::Vector3d u = (axis - normal.dot(axis) * normal).normalized();
  const Eigen::Vector3d v = normal.cross(u);
  std::vector<Point> points(corners.size());
  for (size_t i = 0; i < corners.size(); ++i) {
    const Eigen::Vector3d p = positions[corners[i]].cast<double>();
    points[i] = {p.dot(u), p.dot(v)};
  }
  return points;
}

bool same(const Point& a, const Point& b) { return a.x == b.x && a.y == b.y; }

// In or on the anticlockwise triangle abc (a doubtful sign counts as on).
bool in_or_on(const Point& p, const Point& a, const Point& b, const Point& c) {
  return orient(a, b, p) >= 0 && orient(b, c, p) >= 0 && orient(c, a, p) >= 0;
}

// Ear clipping over a circular list of the corners still uncut.
class EarClipper {
public:
  explicit EarClipper(std::vector<Point> points) : points_(std::move(points)), next_(points_.size()), prev_(points_.size()) {
    const size_t n = points_.size();
    for (size_t i = 0; i < n; ++i) {
      next_[i] = (i + 1) % n;
      prev_[i] = (i + n - 1) % n;
    }
    left_ = n;
    turns_.resize(n);
    for (size_t i = 0; i < n; ++i) set_turn(i);
  }

  PolygonTriangles run() {
    PolygonTriangles out;
    out.triangles.reserve(points_.size() - 2);
    size_t anchor = 0;  // the search for the next ear starts after this corner
    while (left_ > 3) {
      const size_t ear = find_ear(anchor);
      if (ear != kNone) {
        anchor = prev_[ear];
        clip(ear, out);
        continue;
      }
      // No ear: corners that repeat side by side or a run without area first (cutting them
      // loses no area), else the polygon crosses itself and the most convex corner goes.
      const size_t flat = find_flat(anchor);
      const size_t cut = flat != kNone ? flat : most_convex(anchor);
      if (flat == kNone) ++out.forced;
      anchor = prev_[cut];
      clip(cut, out);
    }
    clip(next_[anchor], out);
    return out;
  }

private:
  static constexpr size_t kNone = static_cast<size_t>(-1);
  // Point tests allowed per polygon before the clipper stops looking for true ears (a huge
  // polygon with many reflex corners would otherwise take cubic time); under a second.
  static constexpr size_t kBudget = size_t{50} * 1000 * 1000;

  const Point& at(size_t i) const { return points_[i]; }
  int turn(size_t i) const { return turns_[i]; }
  // Cached turn of corner i; not_convex_ counts the corners left that do not turn left.
  void set_turn(size_t i) {
    turns_[i] = static_cast<int8_t>(orient(at(prev_[i]), at(i), at(next_[i])));
    if (turns_[i] <= 0) ++not_convex_;
  }
  void forget_turn(size_t i) {
    if (turns_[i] <= 0) --not_convex_;
  }

  size_t find_ear(size_t anchor) {
    if (tests_ > kBudget) return kNone;
    size_t i = next_[anchor];
    for (size_t k = 0; k < left_; ++k, i = next_[i])
      if (is_ear(i)) return i;
    return kNone;
  }

  // Convex tip and no other corner in or on the triangle. Corners at the same place as one
  // of the triangle's own (the two ends of a keyhole's bridge) do not block it.
  bool is_ear(size_t i) {
    if (turn(i) <= 0) return false;
    if (not_convex_ == 0) return true;  // every corner turns left: convex, any tip is an ear
    const Point &a = at(prev_[i]), &b = at(i), &c = at(next_[i]);
    for (size_t j = next_[next_[i]]; j != prev_[i]; j = next_[j]) {
      ++tests_;
      const Point& p = at(j);
      if (same(p, a) || same(p, b) || same(p, c)) continue;
      if (in_or_on(p, a, b, c)) return false;
    }
    return true;
  }

  size_t find_flat(size_t anchor) const {
    size_t i = next_[anchor];
    for (size_t k = 0; k < left_; ++k, i = next_[i])
      if (turn(i) == 0) return i;
    return kNone;
  }

  size_t most_convex(size_t anchor) const {
    size_t best = next_[anchor];
    double best_cross = -INFINITY;
    size_t i = best;
    for (size_t k = 0; k < left_; ++k, i = next_[i]) {
      const Point &a = at(prev_[i]), &b = at(i), &c = at(next_[i]);
      const double cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
      if (cross > best_cross) best_cross = cross, best = i;
    }
    return best;
  }

  void clip(size_t i, PolygonTriangles& out) {
    const size_t a = prev_[i], c = next_[i];
    out.triangles.push_back({static_cast<uint32_t>(a), static_cast<uint32_t>(i), static_cast<uint32_t>(c)});
    if (orient(at(a), at(i), at(c)) == 0) ++out.degenerate;
    next_[a] = c;
    prev_[c] = a;
    --left_;
    for (size_t k : {i, a, c}) forget_turn(k);
    set_turn(a);
    set_turn(c);
  }

  std::vector<Point> points_;
  std::vector<size_t> next_, prev_;
  std::vector<int8_t> turns_;
  size_t not_convex_ = 0;
  size_t left_ = 0;
  size_t tests_ = 0;
};

}  // namespace

PolygonTriangles triangulate_polygon(const std::vector<Eigen::Vector3f>& positions, std::span<const uint32_t> corners) {
  if (corners.size() < 3) return {};
  if (corners.size() == 3) return {{{0, 1, 2}}};  // the file's own triangle, as it is
  return EarClipper(project(positions, corners)).run();
}

}  // namespace sensorcl
