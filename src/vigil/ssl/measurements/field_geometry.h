// Field, camera and ball-model facts that the tracker uses, in SI units.
// Filled from SSL_GeometryData when vision sends it; sensible defaults
// (Division A, real-field ball model) otherwise.
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <optional>
#include <utility>
#include <vector>

namespace vigil {

/// The straight two-phase ball model: the ball slides (acc_slide) until its
/// speed falls to k_switch times the speed it was kicked with, then rolls
/// (acc_roll). Accelerations are negative, m/s^2.
struct BallModelStraightTwoPhase {
  double acc_slide_m_s2 = -3.0;  // a leading team's real-field value (ssl-wire.md, 5)
  double acc_roll_m_s2 = -0.26;
  double k_switch = 0.64;
  bool operator==(const BallModelStraightTwoPhase&) const = default;
};

/// Chip kicks: horizontal speed and vertical speed kept at each bounce.
struct BallModelChipFixedLoss {
  double damping_xy_first_hop = 0.80;
  double damping_xy_other_hops = 0.85;
  double damping_z = 0.47;
};

/// A camera's full calibration as SSL-Vision publishes it
/// (SSL_GeometryCameraCalibration), in SI. SSL-Vision's model
/// (ssl-wire.md, 1.5): p_C = R(q) * p_F + t; normalise by depth; radial
/// distortion in normalised coordinates, r_u = r_d * (1 + distortion * r_d^2);
/// pixel = focal_length * p_d + principal point. ssl/sim/ssl_camera_model.h
/// projects and back-projects with it.
struct SslCameraParameters {
  double focal_length_px = 0.0;
  Eigen::Vector2d principal_point_px = Eigen::Vector2d::Zero();
  double distortion = 0.0;  // unitless: it acts on normalised image coordinates
  /// q0, q1, q2 (vector part), q3 (scalar), in wire order; R(q) turns field
  /// into camera axes. Not necessarily of unit length (floats on the wire).
  Eigen::Vector4d q = Eigen::Vector4d(0.0, 0.0, 0.0, 1.0);
  Eigen::Vector3d t_m = Eigen::Vector3d::Zero();  // tx, ty, tz
  int image_width_px = 0;   // 0: not sent
  int image_height_px = 0;
};

struct CameraCalibration {
  CameraCalibration() = default;
  // A constructor rather than aggregate initialisation, so that callers that
  // give only id and centre need not mention the model.
  CameraCalibration(int id, std::optional<Eigen::Vector3d> centre,
                    std::optional<SslCameraParameters> parameters = std::nullopt)
      : camera_id(id), p_FC_m(std::move(centre)), model(std::move(parameters)) {}

  int camera_id = 0;
  /// Camera centre in the field frame, m; from derived_camera_world_* (the
  /// only calibration field grSim fills meaningfully).
  std::optional<Eigen::Vector3d> p_FC_m;
  /// The full calibration, when the source has one (the simulator); decoded
  /// from every geometry packet, though grSim's are placeholders.
  std::optional<SslCameraParameters> model;
};

/// The markings SSL-Vision sends (field lines and arcs), for drawing.
struct FieldLine {
  Eigen::Vector2d p1_m = Eigen::Vector2d::Zero(), p2_m = Eigen::Vector2d::Zero();
  double thickness_m = 0.01;
};
struct FieldArc {
  Eigen::Vector2d center_m = Eigen::Vector2d::Zero();
  double radius_m = 0.0, a1_rad = 0.0, a2_rad = 0.0, thickness_m = 0.01;
};

struct FieldGeometry {
  double field_length_m = 12.0;
  double field_width_m = 9.0;
  double boundary_width_m = 0.3;
  double goal_width_m = 1.8;
  double goal_depth_m = 0.18;
  double ball_radius_m = 0.0215;
  double max_robot_radius_m = 0.09;
  double penalty_area_depth_m = 0.0;  // 0: not sent
  double penalty_area_width_m = 0.0;
  double center_circle_radius_m = 0.0;
  std::vector<FieldLine> lines;  // finite ones only, at most kMaxMarkings
  std::vector<FieldArc> arcs;
  static constexpr std::size_t kMaxMarkings = 64;
  std::vector<CameraCalibration> cameras;
  BallModelStraightTwoPhase straight;
  BallModelChipFixedLoss chip;
  bool has_ball_models = false;  // false: the defaults above are in use
};

}  // namespace vigil
