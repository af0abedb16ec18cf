// Kalman filter for one robot.
//
// State x = [p_x, p_y, theta, v_x, v_y, omega] (m, rad, m/s, rad/s, field
// frame), covariance P (6x6). Constant-velocity model with white
// acceleration noise on each of the three axes; theta is kept wrapped to
// [-pi, pi) and every orientation innovation is wrapped before use, so a
// robot turning through +-pi is one small step, not a spin.
// Measurement: z = [p_x, p_y, theta] or, when vision sent no orientation,
// z = [p_x, p_y].
#pragma once

#include "vigil/core/time.h"
#include "vigil/core/kalman.h"

#include <Eigen/Core>

namespace vigil {

struct RobotFilterOptions {
  double position_sigma_m = 0.003;        // per detection, per axis
  double orientation_sigma_rad = 0.035;   // about 2 deg
  // Nominal unmodelled accelerations: low, so a cruising robot's estimate is
  // smooth; a hard manoeuvre (3-5 m/s^2) raises them through the NIS monitor.
  // (Measured: 0.3 m/s^2 and 3 rad/s^2 against the earlier 0.5 and 10 take
  // grSim's robots from 2.88-3.11 to 2.76-2.93 mm and 1.50-1.73 to
  // 1.24-1.42 deg, and the simulated match's orientation from 1.74 to 1.38
  // deg, its position staying at 3.72-3.74 mm; docs/results.md.)
  double accel_sigma_m_s2 = 0.3;
  double angular_accel_sigma_rad_s2 = 3.0;
  double init_velocity_sigma_m_s = 2.0;
  double init_angular_velocity_sigma_rad_s = 10.0;
  double max_speed_m_s = 5.0;             // clamps runaway estimates
  /// Process noise may grow this much (variance) while innovations show a
  /// manoeuvre the nominal accelerations above do not cover.
  double max_noise_scale = 25.0;
  /// Manoeuvre re-update, as the ball filter's (ball_filter.h): a pose
  /// innovation past this NIS (chi-squared, 3 dof; 11.3 is the 1 % tail) is
  /// applied again against a covariance widened by the manoeuvre
  /// accelerations over the time since the last update, when that is at
  /// most manoeuvre_max_gap_s. 0 turns it off: off by default. With 11.3,
  /// 2 m/s^2 and a base of 0.05 m/s^2 grSim's robots come to 2.45-2.49 mm,
  /// but the simulated match's robots, whose accelerations switch on and
  /// off at once, lose velocity accuracy (98 -> 111 mm/s).
  double manoeuvre_nis = 0.0;
  double manoeuvre_accel_sigma_m_s2 = 4.0;
  double manoeuvre_angular_accel_sigma_rad_s2 = 40.0;
  double manoeuvre_max_gap_s = 0.04;
};

class RobotFilter {
 public:
  using Vec6 = kalman::Vec<6>;
  using Mat6 = kalman::Mat<6>;

  void init(const Eigen::Vector2d& p_m, double theta_rad, TimeS t, const RobotFilterOptions& o);
  void predict(TimeS t, const RobotFilterOptions& o);
  Vec6 peek(TimeS t) const;
  /// peek's position only (no angle to wrap): association's question.
  Eigen::Vector2d position_at(TimeS t) const {
    const double dt = t - t_;
    return dt > 0.0 ? Eigen::Vector2d(x_.head<2>() + dt * x_.segment<2>(3)) : Eigen::Vector2d(x_.head<2>());
  }
  /// Covariance of [p_x p_y theta] predicted to t, without committing (the
  /// pose block of F P F^T + Q only: cheap enough for every output).
  kalman::Mat<3> pose_covariance_at(TimeS t, const RobotFilterOptions& o) const;

  /// Innovation of a full pose (position and orientation).
  kalman::Innovation<3> innovation_pose(const Eigen::Vector2d& p_m, double theta_rad, double weight,
                                        const RobotFilterOptions& o) const;
  void update_pose(const kalman::Innovation<3>& in, const RobotFilterOptions& o);
  /// Position only (vision sent no orientation).
  void update_position(const Eigen::Vector2d& p_m, double weight, const RobotFilterOptions& o);

  Eigen::Vector2d position() const { return x_.head<2>(); }
  double orientation() const { return x_(2); }
  Eigen::Vector2d velocity() const { return x_.segment<2>(3); }
  double angular_velocity() const { return x_(5); }
  const Vec6& state() const { return x_; }
  const Mat6& covariance() const { return P_; }
  TimeS time() const { return t_; }

 private:
  void finish_update(const RobotFilterOptions& o);

  Vec6 x_ = Vec6::Zero();
  Mat6 P_ = Mat6::Identity();
  TimeS t_ = 0.0;
  TimeS t_updated_ = 0.0;  // time of the last update (manoeuvre re-update)
  kalman::NisMonitor nis_;
};

}  // namespace vigil
