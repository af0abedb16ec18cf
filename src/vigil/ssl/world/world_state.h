// What the tracker publishes: the estimated world at one instant, SI units,
// every estimate with its covariance and how it was obtained (visibility).
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/measurements/camera_frame.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <vector>

namespace vigil {

struct BallEstimate {
  std::uint32_t track_id = 0;  // stable while the hypothesis lives
  Eigen::Vector3d p_F_m = Eigen::Vector3d::Zero();    // z: height of the ball centre
  Eigen::Vector3d v_F_m_s = Eigen::Vector3d::Zero();
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();  // of [p_x p_y v_x v_y]
  /// 1: seen by vision at this instant; falls towards 0 the longer the
  /// estimate comes from the predictor alone.
  double visibility = 0.0;
  double score = 0.0;  // hypothesis score, 0..1
  bool dribbled = false;
};

struct RobotEstimate {
  Team team = Team::kYellow;
  int id = 0;
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();
  double orientation_rad = 0.0;
  Eigen::Vector2d v_F_m_s = Eigen::Vector2d::Zero();
  double omega_rad_s = 0.0;
  Eigen::Matrix3d pose_covariance = Eigen::Matrix3d::Zero();  // of [p_x p_y theta]
  double visibility = 0.0;
};

struct KickEvent {
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();   // where the ball was kicked
  Eigen::Vector2d v_F_m_s = Eigen::Vector2d::Zero(); // initial velocity
  double vz_m_s = 0.0;  // initial vertical speed: > 0 for a chip
  bool chip = false;
  TimeS t_start_s = 0.0;
  TimeS t_stop_s = 0.0;                              // predicted
  Eigen::Vector2d p_stop_F_m = Eigen::Vector2d::Zero();
  std::optional<std::pair<Team, int>> kicker;
};

struct WorldState {
  TimeS t_s = 0.0;
  std::vector<BallEstimate> balls;  // the primary ball first
  std::vector<RobotEstimate> robots;
  std::optional<KickEvent> kick;
};

}  // namespace vigil
