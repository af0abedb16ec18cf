#include "vigil/ssl/filters/flight_deceleration.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace vigil {

void HopFit::add(TimeS t, const Eigen::Vector2d& p_m) {
  if (n_ == 0) {
    t0_s_ = t;
    p0_m_ = p_m;
  }
  const double dt = t - t0_s_;
  const Eigen::Vector2d dp = p_m - p0_m_;
  double tk = 1.0;
  for (int k = 0; k < 5; ++k, tk *= dt) {
    st_[k] += tk;
    if (k < 3) sxt_[k] += dp * tk;
  }
  sxx_ += dp.squaredNorm();
  t_last_s_ = dt;
  ++n_;
}

HopFit::Result HopFit::result(int min_points, double min_speed_m_s) const {
  Result r;
  if (n_ < std::max(min_points, 4)) return r;
  Eigen::Matrix3d A;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) A(i, j) = st_[i + j];
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(A);
  if (!lu.isInvertible()) return r;  // all centres at (nearly) one instant
  const Eigen::Matrix3d A_inv = lu.inverse();
  Eigen::Matrix<double, 3, 2> b;
  for (int k = 0; k < 3; ++k) b.row(k) = sxt_[k].transpose();
  const Eigen::Matrix<double, 3, 2> coef = A_inv * b;  // p(t) = c0 + c1 t + c2 t^2, per axis
  // Residual sum of squares of both axes, from the sums: sum |p|^2 - c . b.
  const double rss = std::max(sxx_ - (coef.array() * b.array()).sum(), 0.0);
  const double sigma2 = rss / (2 * n_ - 6);
  const Eigen::Vector2d accel = 2.0 * coef.row(2).transpose();
  const Eigen::Vector2d v_mid = coef.row(1).transpose() + accel * (0.5 * t_last_s_);
  const double speed = v_mid.norm();
  if (!(speed >= min_speed_m_s)) return r;  // no direction to split along
  const Eigen::Vector2d u = v_mid / speed;
  r.ok = true;
  r.decel_m_s2 = -accel.dot(u);
  r.cross_accel_m_s2 = accel.dot(Eigen::Vector2d(-u.y(), u.x()));
  r.variance_m2_s4 = 4.0 * sigma2 * A_inv(2, 2);
  return r;
}

void FlightDecelerationEstimate::add(const HopFit::Result& r, bool has_cross) {
  if (!r.ok) return;
  along.add(r.decel_m_s2, r.variance_m2_s4);
  if (has_cross) cross.add(r.cross_accel_m_s2, r.variance_m2_s4);
}

double FlightDecelerationEstimate::unmodelled_accel_sigma_m_s2() const {
  const double se = along.standard_error();
  const double spread = 0.5 * (along.spread_variance() + cross.spread_variance_about_zero());
  return std::sqrt(spread + se * se);
}

}  // namespace vigil
