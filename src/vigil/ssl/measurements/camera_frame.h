// What one camera saw at one instant, in SI units in the field frame F
// (origin at the centre spot, x towards the right goal, z up). This is the
// only input the estimation core takes from the SSL front end; it carries no
// protobuf, so the core can be driven by a log, a socket, a simulator or a
// test alike.
#pragma once

#include "vigil/core/time.h"

#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <vector>

namespace vigil {

enum class Team : std::uint8_t { kYellow = 0, kBlue = 1 };
constexpr int kNumTeams = 2;
constexpr int kMaxRobotId = 16;  // ids 0..15 per team (SSL rules)

struct BallDetection {
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();  // position on the field
  double confidence = 1.0;                          // vision's own, 0..1
  double z_m = std::numeric_limits<double>::quiet_NaN();  // height when the source sets it
  double area_px = 0.0;
};

struct RobotDetection {
  Team team = Team::kYellow;
  int id = 0;
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();
  double orientation_rad = std::numeric_limits<double>::quiet_NaN();  // NaN when not sent
  double confidence = 1.0;
};

struct CameraFrame {
  int camera_id = 0;
  std::uint32_t frame_number = 0;
  TimeS t_capture_s = 0.0;
  TimeS t_sent_s = 0.0;
  /// When the packet arrived, on the receiver's clock (Unix s); NaN if unknown.
  TimeS t_receive_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<BallDetection> balls;
  std::vector<RobotDetection> robots;
};

}  // namespace vigil
