#include "sensorcl/sensors/noise_models.hpp"

#include <algorithm>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/kernels/philox.h"

namespace sensorcl {
namespace {

bool finite_nonnegative(const Eigen::Vector3d& v) { return v.allFinite() && (v.array() >= 0).all(); }

std::string vec(const Eigen::Vector3d& v) {
  return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) + ")";
}

}  // namespace

Eigen::Vector3d standard_normal3(uint64_t stream, uint64_t index, uint32_t element, uint32_t draw) {
  float z[4];
  scl_gaussian4(scl_random_u32x4(stream, index, element, draw), z);
  return {z[0], z[1], z[2]};
}

void NoiseParams::validate(const std::string& where) const {
  if (!finite_nonnegative(noise_stddev)) throw Error("noise_stddev must be finite and >= 0, got " + vec(noise_stddev), where);
  if (!finite_nonnegative(random_walk_stddev))
    throw Error("random_walk_stddev must be finite and >= 0, got " + vec(random_walk_stddev), where);
  if (!(random_walk_time >= 0) || !std::isfinite(random_walk_time))
    throw Error("random_walk_time must be finite and >= 0 s (0 disables the walk), got " +
                    std::to_string(random_walk_time),
                where);
  if (!finite_nonnegative(markov_stddev))
    throw Error("markov_stddev must be finite and >= 0, got " + vec(markov_stddev), where);
  if (!(markov_time >= 0) || !std::isfinite(markov_time))
    throw Error("markov_time must be finite and >= 0 s (0 disables the Gauss-Markov bias), got " +
                    std::to_string(markov_time),
                where);
  if (!bias.allFinite()) throw Error("bias must be finite", where);
}

Eigen::Vector3d white_noise(const NoiseParams& p, uint64_t stream, uint64_t frame, uint32_t element) {
  if (!p.noise_stddev.any()) return Eigen::Vector3d::Zero();
  return p.noise_stddev.cwiseProduct(standard_normal3(stream, frame, element, kDrawWhite));
}

void BiasProcess::advance(uint64_t step, double dt, uint64_t stream) {
  if (step == 0) {
    walk_.setZero();
    markov_.setZero();
    if (params_.has_markov())
      markov_ = params_.markov_stddev.cwiseProduct(standard_normal3(stream, 0, element_, kDrawMarkovInitial));
    return;
  }
  if (!(dt > 0)) return;  // a repeated time: nothing elapsed
  if (params_.has_random_walk())
    walk_ += std::sqrt(dt / params_.random_walk_time) *
             params_.random_walk_stddev.cwiseProduct(standard_normal3(stream, step, element_, kDrawRandomWalk));
  if (params_.has_markov()) {
    const double phi = std::exp(-dt / params_.markov_time);
    const double q = std::sqrt(std::max(0.0, -std::expm1(-2 * dt / params_.markov_time)));
    markov_ = phi * markov_ +
              q * params_.markov_stddev.cwiseProduct(standard_normal3(stream, step, element_, kDrawMarkov));
  }
}

void AxisParams::validate(const std::string& where) const {
  noise.validate(where);
  if (!scale_error.allFinite() || (scale_error.array() <= -1).any())
    throw Error("scale_error must be finite and > -1, got " + vec(scale_error), where);
  if (!(range > 0)) throw Error("range (saturation) must be > 0, got " + std::to_string(range), where);
}

Eigen::Vector3d apply_axis_model(const AxisParams& p, const Eigen::Vector3d& truth, const Eigen::Vector3d& bias,
                                 uint64_t stream, uint64_t frame, uint32_t element) {
  Eigen::Vector3d out = (Eigen::Vector3d::Ones() + p.scale_error).cwiseProduct(truth) + bias +
                        white_noise(p.noise, stream, frame, element);
  if (std::isfinite(p.range)) out = out.cwiseMax(-p.range).cwiseMin(p.range);
  return out;
}

std::vector<double> allan_deviation(const std::vector<double>& y, const std::vector<size_t>& sizes) {
  const size_t n = y.size();
  // Prefix sums of y - mean (for O(N) per cluster size; the mean removed
  // keeps the differences of large sums accurate).
  double mean = 0;
  for (double v : y) mean += v;
  mean /= std::max<size_t>(n, 1);
  std::vector<double> sum(n + 1, 0.0);
  for (size_t i = 0; i < n; ++i) sum[i + 1] = sum[i] + (y[i] - mean);
  std::vector<double> out;
  out.reserve(sizes.size());
  for (size_t m : sizes) {
    if (m == 0 || n < 2 * m) {
      out.push_back(NAN);
      continue;
    }
    double acc = 0;
    const size_t terms = n - 2 * m + 1;
    for (size_t k = 0; k < terms; ++k) {
      const double d = (sum[k + 2 * m] - 2 * sum[k + m] + sum[k]) / double(m);
      acc += d * d;
    }
    out.push_back(std::sqrt(acc / (2.0 * double(terms))));
  }
  return out;
}

std::vector<size_t> allan_cluster_sizes(size_t n, int per_octave) {
  std::vector<size_t> sizes;
  for (int i = 0;; ++i) {
    const size_t m = static_cast<size_t>(std::llround(std::pow(2.0, double(i) / std::max(1, per_octave))));
    if (m > n / 4) break;
    if (sizes.empty() || m != sizes.back()) sizes.push_back(m);
  }
  return sizes;
}

Channel vector_channel(const char* name, const Eigen::Vector3d& v, const char* unit) {
  return Channel(name, 1, 1, 3, std::vector<float>{float(v.x()), float(v.y()), float(v.z())}, unit);
}

}  // namespace sensorcl
