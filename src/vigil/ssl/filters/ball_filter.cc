#include "vigil/ssl/filters/ball_filter.h"

#include "vigil/ssl/filters/ball_motion.h"

#include <algorithm>

namespace vigil {

void BallFilter::init(const Eigen::Vector2d& z_m, TimeS t, const BallFilterOptions& o) {
  x_ << z_m, 0.0, 0.0;
  P_.setZero();
  const double sp = o.measurement_sigma_m;
  const double sv = o.init_velocity_sigma_m_s;
  P_.diagonal() << sp * sp, sp * sp, sv * sv, sv * sv;
  t_ = t;
  t_updated_ = t_gap_from_ = t;
  s_kick_m_s_ = 0.0;
  t_kick_ = t;
  acc_slide_m_s2_ = 0.0;
  k_switch_ = 1.0;
  nis_ = {};
}

void BallFilter::predict(TimeS t, const BallModelStraightTwoPhase& model, const BallFilterOptions& o) {
  const double dt = t - t_;
  if (dt <= 0.0) return;
  const BallMotion m = advance_ball(x_.head<2>(), x_.tail<2>(), dt, model, s_kick_m_s_);
  x_ << m.p_m, m.v_m_s;
  acc_slide_m_s2_ = model.acc_slide_m_s2;
  k_switch_ = model.k_switch;

  const double q_scale = nis_.q_scale(2, o.max_noise_scale);
  // Unmodelled accelerations (spin, carpet, curved paths) grow with speed; a
  // ball at rest does not wander. A resting ball's covariance therefore
  // stays tight, and a kick out of rest fails the gate at once instead of
  // being smeared over the gap as a slow drift.
  const double speed_factor =
      o.full_noise_speed_m_s > 0.0 ? std::clamp(x_.tail<2>().norm() / o.full_noise_speed_m_s, 0.1, 1.0) : 1.0;
  const double sigma = o.accel_sigma_m_s2 * speed_factor;
  const double q = q_scale * sigma * sigma;
  kalman::predict_covariance_cv<2>(P_, dt, kalman::white_acceleration_q_cv<2>(kalman::Vec<2>(q, q), dt));
  t_ = t;
}

BallFilter::Vec4 BallFilter::peek(TimeS t, const BallModelStraightTwoPhase& model) const {
  const BallMotion m = advance_ball(x_.head<2>(), x_.tail<2>(), t - t_, model, s_kick_m_s_);
  Vec4 x;
  x << m.p_m, m.v_m_s;
  return x;
}

namespace {
kalman::Mat<2> measurement_noise(double weight, const BallFilterOptions& o) {
  const double s2 = o.measurement_sigma_m * o.measurement_sigma_m / std::max(weight, 1e-3);
  return s2 * kalman::Mat<2>::Identity();
}
}  // namespace

// Over a gap of lost frames the prediction is widened to the gap's
// unmodelled acceleration (BallFilterOptions::gap_accel_sigma_m_s2), white
// over the whole time since the motion was last known (t_gap_from_: the
// last update, or a restart of the motion by a kick, a bounce, dribbling or
// a take-over), on top of what predict() added. Not kept in P_ by
// predict(): the gap is only known to be one when the next sighting comes,
// and a ball seen again is updated against it (update()). It steps in at
// gap_min_s: up to there the tight prediction stands (vanish_b05's gaps of
// 1-3 frames), and the published covariance (covariance_with_gap) jumps
// there by the term's size then (about 12 mm at full speed). Scaled by
// speed like predict()'s noise but without its floor: a ball at rest has
// no model to drift from, and hidden for seconds under a robot it keeps a
// gate that a kick out of rest fails.
bool BallFilter::in_gap(const BallFilterOptions& o) const {
  return o.gap_accel_sigma_m_s2 > o.accel_sigma_m_s2 && t_ - t_gap_from_ > o.gap_min_s;
}

BallFilter::Mat4 BallFilter::gap_covariance(const BallFilterOptions& o) const {
  if (!in_gap(o)) return Mat4::Zero();
  const double speed_factor =
      o.full_noise_speed_m_s > 0.0 ? std::min(x_.tail<2>().norm() / o.full_noise_speed_m_s, 1.0) : 1.0;
  const double q = (o.gap_accel_sigma_m_s2 * o.gap_accel_sigma_m_s2 - o.accel_sigma_m_s2 * o.accel_sigma_m_s2) *
                   speed_factor * speed_factor;
  return kalman::white_acceleration_q_cv<2>(kalman::Vec<2>(q, q), t_ - t_gap_from_);
}

// (Called for every sighting and hypothesis: outside a gap, P_ as it is.)
kalman::Innovation<2> BallFilter::innovation(const Eigen::Vector2d& z_m, double weight,
                                             const BallFilterOptions& o) const {
  if (!in_gap(o)) return kalman::innovation_of_head<4, 2>(z_m - x_.head<2>(), P_, measurement_noise(weight, o));
  return kalman::innovation_of_head<4, 2>(z_m - x_.head<2>(), P_ + gap_covariance(o), measurement_noise(weight, o));
}

std::optional<kalman::Innovation<2>> BallFilter::manoeuvre_innovation(const Eigen::Vector2d& z_m, double weight,
                                                                      const BallFilterOptions& o) const {
  const double since_update = t_ - t_updated_;
  if (o.manoeuvre_nis <= 0.0 || since_update <= 0.0 || since_update > o.manoeuvre_max_gap_s) return std::nullopt;
  // Only the position block enters the innovation.
  const double q = o.manoeuvre_accel_sigma_m_s2 * o.manoeuvre_accel_sigma_m_s2;
  const kalman::Mat<2> P_wide = (P_ + gap_covariance(o)).topLeftCorner<2, 2>() +
                                (q * since_update * since_update * since_update / 3.0) * kalman::Mat<2>::Identity();
  return kalman::innovation_of_head<2, 2>(z_m - x_.head<2>(), P_wide, measurement_noise(weight, o));
}

void BallFilter::update(const kalman::Innovation<2>& in, const BallFilterOptions& o) {
  nis_.add(in.nis);
  if (in_gap(o)) P_ += gap_covariance(o);  // in is against it (innovation())
  const double since_update = t_ - t_updated_;
  if (o.manoeuvre_nis > 0.0 && in.nis > o.manoeuvre_nis && since_update > 0.0 &&
      since_update <= o.manoeuvre_max_gap_s) {
    // Widened over the time since the last update: the manoeuvre happened
    // somewhere in it. (Over one frame only, after a gap of lost frames,
    // the velocity would take the whole position innovation as if it arose
    // in that frame.)
    const double q = o.manoeuvre_accel_sigma_m_s2 * o.manoeuvre_accel_sigma_m_s2;
    kalman::apply_update_of_head_widened<4, 2>(x_, P_, in,
                                               kalman::white_acceleration_q_cv<2>(kalman::Vec<2>(q, q), since_update));
  } else {
    kalman::apply_update_of_head<4, 2>(x_, P_, in);
  }
  t_updated_ = t_gap_from_ = t_;
  const double s = x_.tail<2>().norm();
  if (s > o.max_speed_m_s) x_.tail<2>() *= o.max_speed_m_s / s;
  // A speed above the kick speed (the estimate still converging after a
  // kick, a slow push by a robot, noise) raises the kick speed to what that
  // speed implies (implied_kick_speed).
  if (s > s_kick_m_s_) s_kick_m_s_ = std::min(implied_kick_speed(s), o.max_speed_m_s);  // the speed kept, not the one clamped away
}

// The ball has been braked since the kick (t_kick_) at acc_slide if it
// still slides: it was kicked at s plus what the slide took since. But no
// more than s / k_switch: a ball kicked faster would roll already (it rolls
// at s then, as assume_rolling has it). Taking s itself, as if the ball had
// just been kicked, would start a new slide from it: the velocity estimate
// lags behind a kick by a few frames, and the filter then brakes the ball
// at acc_slide long after it rolls (vanish_b05: after each gap its
// prediction fell behind, a kick was declared, and the slide restarted).
double BallFilter::implied_kick_speed(double s) const {
  const double since = std::max(t_ - t_kick_, 0.0);
  const double slid = s + std::max(-acc_slide_m_s2_, 0.0) * since;
  return std::max(s, std::min(slid, s / std::max(k_switch_, 1e-3)));
}

void BallFilter::restart_velocity(const Eigen::Vector2d& v_guess_m_s, const BallFilterOptions& o) {
  x_.tail<2>() = v_guess_m_s;
  const double sv = o.init_velocity_sigma_m_s;
  // The prediction that failed says nothing about where the ball is now:
  // the position is as uncertain as the distance it may have moved since
  // the last frame, so the next update takes the measurement.
  const double sp = 0.05;
  P_.setZero();
  P_.block<2, 2>(0, 0) = sp * sp * Eigen::Matrix2d::Identity();
  P_.block<2, 2>(2, 2) = sv * sv * Eigen::Matrix2d::Identity();
  nis_ = {};
  s_kick_m_s_ = v_guess_m_s.norm();
  t_kick_ = t_gap_from_ = t_;
}

void BallFilter::take_over(const Vec4& x, const Mat4& P, TimeS t, double kick_speed_m_s) {
  x_ = x;
  P_ = 0.5 * (P + P.transpose());
  t_ = t;
  t_updated_ = t_gap_from_ = t;
  s_kick_m_s_ = kick_speed_m_s;
  t_kick_ = t;
  nis_ = {};
}

void BallFilter::set_motion(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s,
                            double extra_pos_sigma_m, double extra_vel_sigma_m_s) {
  x_ << p_m, v_m_s;
  P_.block<2, 2>(0, 0) += extra_pos_sigma_m * extra_pos_sigma_m * Eigen::Matrix2d::Identity();
  P_.block<2, 2>(2, 2) += extra_vel_sigma_m_s * extra_vel_sigma_m_s * Eigen::Matrix2d::Identity();
  s_kick_m_s_ = v_m_s.norm();
  t_kick_ = t_gap_from_ = t_;
}

}  // namespace vigil
