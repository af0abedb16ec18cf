// Kalman filter for one ball rolling on the floor.
//
// State x = [p_x, p_y, v_x, v_y] (m, m/s, field frame), covariance P (4x4).
// Process model: the straight two-phase model of ball_motion.h moves the
// mean exactly; the covariance is propagated with the constant-velocity
// Jacobian F = [I dt*I; 0 I] plus white-acceleration noise Q. Using the CV
// Jacobian (not the model's, which is zero for a ball at rest) keeps a
// resting ball able to start moving: position innovations still reach the
// velocity through P's cross terms.
// Measurement model: z = [p_x, p_y] + noise, R = sigma^2 I / weight.
#pragma once

#include "vigil/core/time.h"
#include "vigil/core/kalman.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

#include <algorithm>
#include <optional>

namespace vigil {

struct BallFilterOptions {
  /// 1-sigma noise of one detection, per axis. SSL-Vision: 2-5 mm.
  double measurement_sigma_m = 0.003;
  /// Unmodelled acceleration (carpet bumps, spin, model error), 1-sigma
  /// over one second. Small: a rolling ball is very predictable, and what
  /// the model does not know (a push, a curve) the manoeuvre re-update and
  /// the running NIS scale below take up. With the manoeuvre gate
  /// (BallHypothesesOptions::manoeuvre_gate), 0.05 averages a rolling ball
  /// over more frames than 0.2 would (ball median on passes 1.44 against
  /// 1.81 mm, vanish_b05 1.97 against 2.29); long gaps get their own,
  /// gap_accel_sigma_m_s2. docs/results.md.
  double accel_sigma_m_s2 = 0.05;
  /// ...at this speed and above; slower balls get proportionally less (down
  /// to a tenth), a ball at rest stays put. 0: the same noise at any speed.
  double full_noise_speed_m_s = 3.0;
  /// Velocity uncertainty of a new track or after a kick.
  double init_velocity_sigma_m_s = 3.0;
  /// No legal kick is faster (6.5 m/s rule limit, plus margin).
  double max_speed_m_s = 8.0;
  /// Process noise may grow this much (variance) while innovations show the
  /// model lagging (a push, a curve, a wrong deceleration).
  double max_noise_scale = 25.0;
  /// Manoeuvre re-update: an innovation beyond this NIS (chi-squared, 2
  /// dof; 11.5 is the 0.3 % tail) is not believed to be noise. The covariance
  /// is widened by manoeuvre_accel_sigma_m_s2 over the time since the last
  /// update and the same measurement is applied against it, so a push, a
  /// curve or a hop is followed in the frame it shows instead of after the
  /// running NIS average has caught up. Only after a short gap (at most
  /// manoeuvre_max_gap_s since the last update): after a longer one the
  /// prediction is uncertain already, and widening it further hands the
  /// velocity to one noisy measurement (measured: it costs the lost-frame
  /// experiment more than it gains). 0 turns it off. Not 9.2, the 1 % tail:
  /// against the tight prediction of accel_sigma_m_s2 0.05 a noise spike
  /// would widen the filter and take its velocity 0.7 m/s off (vanish_b05
  /// at 1.43 s).
  double manoeuvre_nis = 11.5;
  double manoeuvre_accel_sigma_m_s2 = 4.0;
  double manoeuvre_max_gap_s = 0.04;
  /// A sighting after a gap of lost frames longer than gap_min_s is gated
  /// and applied against a prediction widened to this unmodelled
  /// acceleration over the whole gap (instead of accel_sigma_m_s2): the
  /// model's small errors (a deceleration off by a little, a slight curve)
  /// add up over a long gap, and against the tight prediction the ball
  /// seen again looked kicked, its velocity restarted from a guess. Short
  /// gaps (vanish_b05's 1-3 frames) keep the tight prediction. The gap
  /// runs from the last update or restart of the motion, and is scaled by
  /// speed (nothing at rest). (With accel_sigma_m_s2 0.05 and without it,
  /// 90 % of frames lost on `vigil sim passes --seed 7 --duration 20`: 95.8
  /// % within 100 mm at accel 0.2 -> 91.9 %; with it 95.8 %. On grSim's
  /// passes 88.3 -> 88.6 %.) <= accel_sigma_m_s2: off.
  double gap_accel_sigma_m_s2 = 0.5;
  double gap_min_s = 0.12;
};

class BallFilter {
 public:
  using Vec4 = kalman::Vec<4>;
  using Mat4 = kalman::Mat<4>;

  void init(const Eigen::Vector2d& z_m, TimeS t, const BallFilterOptions& o);

  /// Moves the state to time t (t >= time()); a zero-length predict changes
  /// nothing.
  void predict(TimeS t, const BallModelStraightTwoPhase& model, const BallFilterOptions& o);

  /// Predicted state at t without committing (for outputs between frames).
  Vec4 peek(TimeS t, const BallModelStraightTwoPhase& model) const;

  kalman::Innovation<2> innovation(const Eigen::Vector2d& z_m, double weight,
                                   const BallFilterOptions& o) const;
  void update(const kalman::Innovation<2>& in, const BallFilterOptions& o);

  /// The innovation against the prediction widened as update() widens it
  /// for a manoeuvre (manoeuvre_accel_sigma_m_s2 over the time since the
  /// last update), or nothing when update() would not widen it (the
  /// manoeuvre re-update off, or a gap longer than manoeuvre_max_gap_s).
  /// A sighting outside the ordinary gate but inside this one is the ball
  /// turning, braking or jittering more than the model allows, which the
  /// re-update follows; only one outside both is a kick.
  std::optional<kalman::Innovation<2>> manoeuvre_innovation(const Eigen::Vector2d& z_m, double weight,
                                                            const BallFilterOptions& o) const;

  /// A kick or a collision: the motion is unknown again. Keeps the position
  /// mean with a wide covariance (the next update takes the measurement),
  /// sets the velocity to v_guess with a wide covariance, and restarts the
  /// two-phase model from the new speed.
  void restart_velocity(const Eigen::Vector2d& v_guess_m_s, const BallFilterOptions& o);

  /// The ball rolls already (its slide is over): the phase bookkeeping
  /// restarts as if it had been kicked at speed / k_switch.
  void assume_rolling(const BallModelStraightTwoPhase& model) {
    s_kick_m_s_ = x_.tail<2>().norm() / std::max(model.k_switch, 1e-3);
  }

  /// The ball slides again from its current speed: a wall reversed its
  /// motion against its spin, so the floor's friction brakes it hard until
  /// it rolls at k_switch of that speed.
  void restart_slide() {
    s_kick_m_s_ = x_.tail<2>().norm();
    t_kick_ = t_;
  }

  /// Takes over a ball from another filter (the chip filter, on landing):
  /// state, covariance and time as given; the ball slides from speed
  /// kick_speed on.
  void take_over(const Vec4& x, const Mat4& P, TimeS t, double kick_speed_m_s);

  /// Overrides the mean (contact model: bounce, dribbling), inflating P.
  void set_motion(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s, double extra_pos_sigma_m,
                  double extra_vel_sigma_m_s);

  Eigen::Vector2d position() const { return x_.head<2>(); }
  Eigen::Vector2d velocity() const { return x_.tail<2>(); }
  const Vec4& state() const { return x_; }
  const Mat4& covariance() const { return P_; }
  /// The covariance as the next sighting will be gated against it: with
  /// the widening of a gap of lost frames (gap_accel_sigma_m_s2), which
  /// P_ takes on only at that sighting. What the world publishes.
  Mat4 covariance_with_gap(const BallFilterOptions& o) const { return P_ + gap_covariance(o); }
  /// The extra covariance of the gap since the motion was last known (the
  /// last update, or a restart of it; zero up to gap_min_s; ball_filter.cc).
  Mat4 gap_covariance(const BallFilterOptions& o) const;
  /// Whether the time since the motion was last known is a gap (gap_min_s).
  bool in_gap(const BallFilterOptions& o) const;
  TimeS time() const { return t_; }
  double kick_speed() const { return s_kick_m_s_; }

 private:
  /// The kick speed a speed estimate above the current one implies
  /// (ball_filter.cc).
  double implied_kick_speed(double speed_m_s) const;

  Vec4 x_ = Vec4::Zero();
  Mat4 P_ = Mat4::Identity();
  TimeS t_ = 0.0;
  double s_kick_m_s_ = 0.0;  // speed at the last kick: decides slide vs roll
  TimeS t_updated_ = 0.0;    // time of the last update (manoeuvre re-update)
  TimeS t_gap_from_ = 0.0;   // since when the motion is unknown but for the model (gap_covariance)
  TimeS t_kick_ = 0.0;       // when the slide from s_kick_m_s_ started
  double acc_slide_m_s2_ = 0.0, k_switch_ = 1.0;  // the model of the last predict
  kalman::NisMonitor nis_;
};

}  // namespace vigil
