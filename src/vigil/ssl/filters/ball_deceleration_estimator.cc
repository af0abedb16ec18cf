#include "vigil/ssl/filters/ball_deceleration_estimator.h"

#include <Eigen/Dense>

#include <algorithm>

namespace vigil {

void RollingSegmentFit::start(const Eigen::Vector2d& p0_m, const Eigen::Vector2d& direction, TimeS t0) {
  active_ = true;
  p0_ = p0_m;
  u_ = direction.normalized();
  t0_ = t_last_ = t0;
  S_.fill(0.0);
  Sx_.fill(0.0);
}

void RollingSegmentFit::add(const Eigen::Vector2d& z_m, TimeS t) {
  if (!active_) return;
  const double tt = t - t0_;  // relative time keeps the sums well conditioned
  const double s = (z_m - p0_).dot(u_);
  double tk = 1.0;
  for (int k = 0; k < 5; ++k) {
    S_[k] += tk;
    if (k < 3) Sx_[k] += tk * s;
    tk *= tt;
  }
  t_last_ = std::max(t_last_, t);
}

bool RollingSegmentFit::solve(Eigen::Vector3d& coeffs) const {
  // Normal equations for s = c0 + c1 t + c2 t^2.
  Eigen::Matrix3d A;
  A << S_[0], S_[1], S_[2], S_[1], S_[2], S_[3], S_[2], S_[3], S_[4];
  const Eigen::Vector3d b(Sx_[0], Sx_[1], Sx_[2]);
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (lu.rank() < 3) return false;
  const Eigen::Vector3d c = lu.solve(b);
  coeffs << c(0), c(1), 2.0 * c(2);
  return true;
}

bool BallDecelerationEstimator::add_segment(const RollingSegmentFit& fit, const DecelerationEstimatorOptions& o) {
  if (fit.samples() < o.min_samples || fit.duration() < o.min_duration_s) return false;
  Eigen::Vector3d c;
  if (!fit.solve(c)) return false;
  const double v0 = c(1), a = c(2);
  const double v_end = v0 + a * fit.duration();
  // Too slow: the ball may have stopped inside the window, which biases a.
  if (v0 < o.min_speed_m_s || v_end < 0.5 * o.min_speed_m_s) return false;
  if (a < o.bounds_m_s2[0] || a > o.bounds_m_s2[1]) return false;
  // Each sample counts once; a long segment outweighs a short one.
  const double w = static_cast<double>(fit.samples());
  weighted_sum_ += w * a;
  weight_ += w;
  ++segments_;
  return true;
}

}  // namespace vigil
