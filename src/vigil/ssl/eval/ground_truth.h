// Ground truth of a capture: where the ball and every robot really were at
// each frame. Reads the simulator truth files (ssl-wire captures'
// NAME.sim_ball.csv / NAME.sim_robots.csv layout, mm) into SI.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/measurements/camera_frame.h"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace vigil {

struct BallTruth {
  std::uint32_t frame_number = 0;
  TimeS t_s = 0;
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_m_s = Eigen::Vector3d::Zero();
};

struct RobotTruth {
  std::uint32_t frame_number = 0;
  TimeS t_s = 0;
  Team team = Team::kYellow;
  int id = 0;
  Eigen::Vector2d p_m = Eigen::Vector2d::Zero();
  double orientation_rad = 0;
  Eigen::Vector2d v_m_s = Eigen::Vector2d::Zero();
};

struct GroundTruth {
  std::vector<BallTruth> balls;    // sorted by t
  std::vector<RobotTruth> robots;  // sorted by t
  /// Index of the truth row at t (within tol), or -1.
  long ball_at(TimeS t, double tol = 1e-3) const;
  /// Rows [first, last) of robots at t (within tol).
  std::pair<std::size_t, std::size_t> robots_at(TimeS t, double tol = 1e-3) const;
};

/// Reads ball truth (header frame_number,t_capture_s,x_mm,y_mm,z_mm,
/// vx_mm_s,vy_mm_s,vz_mm_s) and, if robots_csv is not empty, robot truth
/// (frame_number,t_capture_s,team,id,x_mm,y_mm,orientation_rad,vx_mm_s,
/// vy_mm_s). Throws std::runtime_error naming file, line and column on bad
/// input.
GroundTruth read_ground_truth(const std::string& ball_csv, const std::string& robots_csv);

/// Writes truth in the same layout (mm), so that read_ground_truth and the
/// grSim captures' tools read it.
void write_ground_truth(const GroundTruth& truth, const std::string& ball_csv, const std::string& robots_csv);

}  // namespace vigil
