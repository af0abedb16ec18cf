#include "vigil/ssl/filters/robot_filter.h"

#include "vigil/core/angle.h"

#include <algorithm>

namespace vigil {

void RobotFilter::init(const Eigen::Vector2d& p_m, double theta_rad, TimeS t, const RobotFilterOptions& o) {
  x_ << p_m, wrap_angle(theta_rad), 0.0, 0.0, 0.0;
  P_.setZero();
  const double sp = o.position_sigma_m, sa = o.orientation_sigma_rad;
  const double sv = o.init_velocity_sigma_m_s, sw = o.init_angular_velocity_sigma_rad_s;
  P_.diagonal() << sp * sp, sp * sp, sa * sa, sv * sv, sv * sv, sw * sw;
  t_ = t;
  t_updated_ = t;
  nis_ = {};
}

void RobotFilter::predict(TimeS t, const RobotFilterOptions& o) {
  const double dt = t - t_;
  if (dt <= 0.0) return;
  x_.head<3>() += dt * x_.tail<3>();
  x_(2) = wrap_angle(x_(2));
  const double m = nis_.q_scale(3, o.max_noise_scale);
  const kalman::Vec<3> q(m * o.accel_sigma_m_s2 * o.accel_sigma_m_s2, m * o.accel_sigma_m_s2 * o.accel_sigma_m_s2,
                         m * o.angular_accel_sigma_rad_s2 * o.angular_accel_sigma_rad_s2);
  kalman::predict_covariance_cv<3>(P_, dt, kalman::white_acceleration_q_cv<3>(q, dt));
  t_ = t;
}

RobotFilter::Vec6 RobotFilter::peek(TimeS t) const {
  Vec6 x = x_;
  const double dt = t - t_;
  if (dt > 0.0) {
    x.head<3>() += dt * x.tail<3>();
    x(2) = wrap_angle(x(2));
  }
  return x;
}

kalman::Mat<3> RobotFilter::pose_covariance_at(TimeS t, const RobotFilterOptions& o) const {
  const double dt = std::max(t - t_, 0.0);
  kalman::Mat<3> P = P_.topLeftCorner<3, 3>() + dt * (P_.topRightCorner<3, 3>() + P_.bottomLeftCorner<3, 3>()) +
                     dt * dt * P_.bottomRightCorner<3, 3>();
  const double q_pos = o.accel_sigma_m_s2 * o.accel_sigma_m_s2 * dt * dt * dt / 3.0;
  P.diagonal() += Eigen::Vector3d(q_pos, q_pos,
                                  o.angular_accel_sigma_rad_s2 * o.angular_accel_sigma_rad_s2 * dt * dt * dt / 3.0);
  return P;
}

namespace {
kalman::Mat<3> pose_noise(double weight, const RobotFilterOptions& o) {
  const double w = std::max(weight, 1e-3);
  kalman::Mat<3> R = kalman::Mat<3>::Zero();
  R.diagonal() << o.position_sigma_m * o.position_sigma_m / w, o.position_sigma_m * o.position_sigma_m / w,
      o.orientation_sigma_rad * o.orientation_sigma_rad / w;
  return R;
}
}  // namespace

kalman::Innovation<3> RobotFilter::innovation_pose(const Eigen::Vector2d& p_m, double theta_rad,
                                                   double weight, const RobotFilterOptions& o) const {
  kalman::Vec<3> y;
  y << p_m - x_.head<2>(), wrap_angle(theta_rad - x_(2));
  return kalman::innovation_of_head<6, 3>(y, P_, pose_noise(weight, o));
}

void RobotFilter::update_pose(const kalman::Innovation<3>& in, const RobotFilterOptions& o) {
  nis_.add(in.nis);
  const double since_update = t_ - t_updated_;
  if (o.manoeuvre_nis > 0.0 && in.nis > o.manoeuvre_nis && since_update > 0.0 &&
      since_update <= o.manoeuvre_max_gap_s) {
    // The same measurement against a covariance widened by a manoeuvre
    // somewhere since the last update (ball_filter.cc says why).
    const double qa = o.manoeuvre_accel_sigma_m_s2 * o.manoeuvre_accel_sigma_m_s2;
    const double qw = o.manoeuvre_angular_accel_sigma_rad_s2 * o.manoeuvre_angular_accel_sigma_rad_s2;
    kalman::apply_update_of_head_widened<6, 3>(
        x_, P_, in, kalman::white_acceleration_q_cv<3>(kalman::Vec<3>(qa, qa, qw), since_update));
  } else {
    kalman::apply_update_of_head<6, 3>(x_, P_, in);
  }
  finish_update(o);
}

void RobotFilter::update_position(const Eigen::Vector2d& p_m, double weight, const RobotFilterOptions& o) {
  const kalman::Mat<2> R = pose_noise(weight, o).topLeftCorner<2, 2>();
  const auto in = kalman::innovation_of_head<6, 2>(p_m - x_.head<2>(), P_, R);
  nis_.add(in.nis * 1.5);  // scaled to the 3-dof expectation
  kalman::apply_update_of_head<6, 2>(x_, P_, in);
  finish_update(o);
}

void RobotFilter::finish_update(const RobotFilterOptions& o) {
  t_updated_ = t_;
  x_(2) = wrap_angle(x_(2));
  const double s = x_.segment<2>(3).norm();
  if (s > o.max_speed_m_s) x_.segment<2>(3) *= o.max_speed_m_s / s;
}

}  // namespace vigil
