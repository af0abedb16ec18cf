// Field, camera and ball-model facts that the tracker uses, in SI units.
// Filled from SSL_GeometryData when vision sends it; sensible defaults
// (Division A, real-field ball model) otherwise.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace vigil {

/// The straight two-phase ball model: the ball slides (acc_slide) until its
/// speed falls to k_switch times the speed it was kicked with, then rolls
/// (acc_roll). Accelerations are negative, m/s^2.
struct BallModelStraightTwoPhase {
  double acc_slide_m_s2 = -3.0;  // a leading team's real-field value (ssl-wire.md, 5)
  double acc_roll_m_s2 = -0.26;
  double k_switch = 0.64;
};

/// Chip kicks: horizontal speed and vertical speed kept at each bounce.
struct BallModelChipFixedLoss {
  double damping_xy_first_hop = 0.80;
  double damping_xy_other_hops = 0.85;
  double damping_z = 0.47;
};

struct CameraCalibration {
  int camera_id = 0;
  /// Camera centre in the field frame, m; from derived_camera_world_* (the
  /// only calibration field grSim fills meaningfully).
  std::optional<Eigen::Vector3d> p_FC_m;
};

struct FieldGeometry {
  double field_length_m = 12.0;
  double field_width_m = 9.0;
  double boundary_width_m = 0.3;
  double ball_radius_m = 0.0215;
  double max_robot_radius_m = 0.09;
  std::vector<CameraCalibration> cameras;
  BallModelStraightTwoPhase straight;
  BallModelChipFixedLoss chip;
  bool has_ball_models = false;  // false: the defaults above are in use
};

}  // namespace vigil
