// Learns how fast the ball really decelerates while rolling, online, from
// raw measurements. Published ball-model parameters can be wrong (grSim's
// are), and a predictor with the wrong deceleration fails exactly when it is
// needed: through long gaps.
//
// Per free-rolling segment (no kick, bounce or contact), the distance along
// the direction of motion is fitted by least squares to
//     s(t) = s0 + v0 t + a t^2 / 2,
// with running sums only (constant memory). A finished segment that is long
// and fast enough contributes its a to a weighted average that replaces the
// model's acc_roll once enough evidence has been seen.
#pragma once

#include "vigil/core/time.h"

#include <Eigen/Core>

#include <array>

namespace vigil {

struct DecelerationEstimatorOptions {
  int min_samples = 20;
  double min_duration_s = 0.3;
  double min_speed_m_s = 0.25;   // slower segments stop within the window
  double min_total_weight = 60;  // samples before the estimate is used
  double bounds_m_s2[2] = {-3.0, -0.02};
};

/// Running least-squares fit of one segment.
class RollingSegmentFit {
 public:
  void start(const Eigen::Vector2d& p0_m, const Eigen::Vector2d& direction, TimeS t0);
  void add(const Eigen::Vector2d& z_m, TimeS t);
  bool active() const { return active_; }
  void stop() { active_ = false; }
  int samples() const { return static_cast<int>(S_[0]); }
  double duration() const { return t_last_ - t0_; }
  /// Fitted [s0, v0, a]; false when the fit is singular.
  bool solve(Eigen::Vector3d& coeffs) const;

 private:
  bool active_ = false;
  Eigen::Vector2d p0_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d u_ = Eigen::Vector2d::UnitX();
  TimeS t0_ = 0.0, t_last_ = 0.0;
  std::array<double, 5> S_{};  // sum t^k, k = 0..4
  std::array<double, 3> Sx_{}; // sum t^k s, k = 0..2
};

class BallDecelerationEstimator {
 public:
  /// Folds a finished segment in if it qualifies; returns whether it did.
  bool add_segment(const RollingSegmentFit& fit, const DecelerationEstimatorOptions& o);
  bool ready(const DecelerationEstimatorOptions& o) const { return weight_ >= o.min_total_weight; }
  double acc_roll_m_s2() const { return weight_ > 0 ? weighted_sum_ / weight_ : 0.0; }
  int segments() const { return segments_; }

 private:
  double weighted_sum_ = 0.0;
  double weight_ = 0.0;
  int segments_ = 0;
};

}  // namespace vigil
