#pragma once
// Host-side models shared by the lockstep sensors (GPS, IMU, magnetometer):
//
//   * NoiseParams / BiasProcess / white_noise: the noise of one 3-axis
//     quantity - white Gaussian noise per output sample, a bias random walk
//     (report eq. 6.1 / 6.2), a first-order Gauss-Markov bias and a constant
//     bias. One implementation, used by all three sensors.
//   * TruthHistory: the ground-truth samples a lockstep sensor collects at
//     every dynamics step, and their average over a collection window.
//
// Randomness comes only from kernels/philox.h, keyed by
//   (stream, index, element, draw)
// with index = frame k for per-frame effects (white noise) and index = the
// sensor's own step counter (0 for its first on_step) for per-step effects
// (bias processes), element = which quantity of the sensor (accelerometer 0,
// gyroscope 1, ...), and draw = the effect (NoiseDraw): the same seed gives
// byte-identical outputs, whatever other sensors exist.
//
// Mapping to the report (eq. 6.1 / 6.2, after Shah et al.), per axis:
//   noise_stddev        = r_a   std dev of eta_a, the white noise added to each
//                               output sample (the report calls r_a a
//                               "variance" but writes N(0, r_a) and Chrono
//                               uses it as a standard deviation; so do we).
//   random_walk_stddev  = b_0   } the bias b_t = b_{t-1} + eta_b with
//   random_walk_time    = t_a   } eta_b ~ N(0, b_0 sqrt(dt / t_a)).
//       Named as standard deviations: starting from 0, the bias after t
//       seconds has std dev b_0 sqrt(t / t_a), i.e. b_0 after t_a seconds
//       (rate random walk density K = b_0 / sqrt(t_a), units/sqrt(s)).
//       random_walk_time = 0 disables the walk (the report's t_a = 0).
//       dt is the dynamics step: the walk is advanced at every on_step, not
//       at every output frame as in Chrono. The variance growth per second,
//       b_0^2 / t_a, is the same either way, so the bias statistics at frame
//       times do not depend on the step or on the output rate.
//   markov_stddev, markov_time: first-order Gauss-Markov bias, stationary
//       std dev sigma and correlation time tau, discretised exactly:
//         b_i = e^(-dt/tau) b_{i-1} + sigma sqrt(1 - e^(-2 dt/tau)) eta,
//       starting from a stationary draw N(0, sigma^2). 0 disables.
//   bias: a constant offset.
#include <cmath>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/frame.hpp"

namespace sensorcl {

// Disjoint Philox draw words of the lockstep noise effects.
enum NoiseDraw : uint32_t {
  kDrawWhite = 0,         // index = frame
  kDrawRandomWalk = 1,    // index = step
  kDrawMarkov = 2,        // index = step
  kDrawMarkovInitial = 3  // index = 0
};

// Three standard normals for (stream, index, element, draw).
SENSORCL_API Eigen::Vector3d standard_normal3(uint64_t stream, uint64_t index, uint32_t element, uint32_t draw);

struct SENSORCL_API NoiseParams {
  Eigen::Vector3d noise_stddev = Eigen::Vector3d::Zero();        // r_a, per output sample
  Eigen::Vector3d random_walk_stddev = Eigen::Vector3d::Zero();  // b_0 (after random_walk_time seconds)
  double random_walk_time = 0;                                   // t_a, s; 0 = no walk
  Eigen::Vector3d markov_stddev = Eigen::Vector3d::Zero();       // stationary sigma
  double markov_time = 0;                                        // tau, s; 0 = no Gauss-Markov bias
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();                // constant

  // Throws sensorcl::Error (where: `where`) for negative or non-finite values.
  void validate(const std::string& where) const;
  bool has_random_walk() const { return random_walk_time > 0 && random_walk_stddev.any(); }
  bool has_markov() const { return markov_time > 0 && markov_stddev.any(); }
};

// White noise of frame k: noise_stddev (per axis) times standard normals.
SENSORCL_API Eigen::Vector3d white_noise(const NoiseParams&, uint64_t stream, uint64_t frame, uint32_t element);

// The time-varying bias of one quantity: random walk + Gauss-Markov +
// constant, advanced step by step.
class SENSORCL_API BiasProcess {
public:
  BiasProcess() = default;
  BiasProcess(const NoiseParams& params, uint32_t element) : params_(params), element_(element) {}
  // The value at the sensor's step `step` (0, 1, 2, ... in order), dt after
  // the previous one (ignored for step 0).
  void advance(uint64_t step, double dt, uint64_t stream);
  Eigen::Vector3d value() const { return params_.bias + walk_ + markov_; }

private:
  NoiseParams params_;
  uint32_t element_ = 0;
  Eigen::Vector3d walk_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d markov_ = Eigen::Vector3d::Zero();
};

// Ground truth of a lockstep sensor: C three-vectors per dynamics step (for
// the IMU: specific force and angular rate in the sensor frame) plus, filled
// lazily when frames are made (the seed is known only then), the value of C
// bias processes at that step.
//
// Window average (documented rule of every lockstep sensor): the truth is
// taken as the piecewise-linear function of time through the samples, and a
// frame reports its mean over [start, end]:
//   window > 0: (1 / window) * integral over [start, end] - the trapezoid
//               rule over the samples inside, with the interpolated values at
//               start and end: exact for motion linear between steps, and
//               independent of whether steps land on the window's ends
//               (a body at constant velocity reports the window midpoint).
//   window = 0: the value interpolated at the frame time from the two
//               samples around it (the dynamics step need not land on frame
//               times).
// Before the first sample (e.g. frame 0 at t = 0 when the first update()
// comes after the first step) the first sample is held; call
// SensorManager::update() once before the first step to record t = 0.
template <int C>
class SENSORCL_API TruthHistory {
public:
  using Values = Eigen::Matrix<double, 3, C>;
  struct Sample {
    double t;
    uint64_t step;
    Values truth;
    Values bias;  // valid once processed
  };

  void add(double t, const Values& truth) { samples_.push_back({t, steps_++, truth, Values::Zero()}); }
  bool empty() const { return samples_.empty(); }

  // Advances the bias processes through every sample not yet processed.
  void process(BiasProcess (&bias)[C], uint64_t stream) {
    for (size_t i = processed_; i < samples_.size(); ++i) {
      Sample& s = samples_[i];
      const double dt = have_last_ ? s.t - last_t_ : 0.0;
      for (int c = 0; c < C; ++c) {
        bias[c].advance(s.step, dt, stream);
        s.bias.col(c) = bias[c].value();
      }
      last_t_ = s.t;
      have_last_ = true;
    }
    processed_ = samples_.size();
  }

  // Mean over [start, end] (rule above) of the truth, or of the bias
  // (process() first).
  enum class Part { truth, bias };
  Values average(double start, double end, Part part) const {
    auto value = [part](const Sample& s) -> const Values& { return part == Part::truth ? s.truth : s.bias; };
    if (samples_.empty()) return Values::Zero();
    if (!(end > start)) return at(start, value);
    // Integral of the interpolant over [start, end], piece by piece.
    Values sum = Values::Zero();
    double covered = 0;
    double t_prev = start;
    Values v_prev = at(start, value);
    for (const Sample& s : samples_) {
      if (s.t <= start) continue;
      if (s.t >= end) break;
      const Values v = value(s);
      sum += 0.5 * (s.t - t_prev) * (v_prev + v);
      covered += s.t - t_prev;
      t_prev = s.t;
      v_prev = v;
    }
    const Values v_end = at(end, value);
    sum += 0.5 * (end - t_prev) * (v_prev + v_end);
    covered += end - t_prev;
    return sum / covered;
  }

  // Drops samples no window starting at or after `t` needs (keeps the last
  // one at or before t, for interpolation). Only processed samples go.
  void drop_before(double t) {
    while (samples_.size() > 1 && processed_ > 1 && samples_[1].t <= t) {
      samples_.pop_front();
      --processed_;
    }
  }

  size_t size() const { return samples_.size(); }
  uint64_t steps() const { return steps_; }

private:
  template <class F>
  Values at(double t, F value) const {
    if (t <= samples_.front().t) return value(samples_.front());
    if (t >= samples_.back().t) return value(samples_.back());
    size_t hi = 1;
    while (samples_[hi].t < t) ++hi;
    const Sample& a = samples_[hi - 1];
    const Sample& b = samples_[hi];
    const double s = (t - a.t) / (b.t - a.t);
    return (1 - s) * value(a) + s * value(b);
  }

  std::deque<Sample> samples_;
  size_t processed_ = 0;
  uint64_t steps_ = 0;
  double last_t_ = 0;
  bool have_last_ = false;
};

// Output model of an inertial or magnetic 3-axis channel:
//   out = (1 + scale_error) * truth + bias(t) + white, each axis clamped to +-range.
struct SENSORCL_API AxisParams {
  NoiseParams noise;
  Eigen::Vector3d scale_error = Eigen::Vector3d::Zero();  // 0.01 = reads 1% high
  double range = INFINITY;                                // saturation, > 0
  void validate(const std::string& where) const;
};

// Applies scale, the given averaged bias, white noise of frame k and the
// saturation to an averaged truth.
SENSORCL_API Eigen::Vector3d apply_axis_model(const AxisParams&, const Eigen::Vector3d& truth, const Eigen::Vector3d& bias,
                                 uint64_t stream, uint64_t frame, uint32_t element);

// Overlapping Allan deviation of the series y (equally spaced samples) at
// cluster sizes m (tau = m * sample period):
//   AVAR(m) = 1 / (2 (N - 2m + 1)) * sum_k (ybar_{k+m} - ybar_k)^2,
// ybar_k the mean of y[k .. k+m-1]. NaN where N < 2m.
SENSORCL_API std::vector<double> allan_deviation(const std::vector<double>& y, const std::vector<size_t>& m);
// Cluster sizes 1, 2, 4, ... up to N / 4 plus points in between
// (`per_octave` per factor of two), for plots.
SENSORCL_API std::vector<size_t> allan_cluster_sizes(size_t n, int per_octave = 4);

// A float32 channel of one 3-vector in `unit`.
SENSORCL_API Channel vector_channel(const char* name, const Eigen::Vector3d& v, const char* unit);

}  // namespace sensorcl
