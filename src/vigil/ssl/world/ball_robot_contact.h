// How a ball and the robots around it interact, for the predictor:
//  - a ball that runs into a robot's hull bounces off it, losing speed
//    (restitution e along the contact normal, friction along the tangent);
//  - a ball resting against a robot's dribbler moves with the robot;
//  - a ball that a robot hides from a camera (the line of sight from the
//    camera to the ball passes through the robot's body) is not "missed" by
//    that camera, so its hypothesis is kept alive longer.
// Robots are cylinders of radius r and height h; the ball a sphere. All of
// this is geometry on the current estimates; it reads no clock.
#pragma once

#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

#include <optional>
#include <span>

namespace vigil {

struct RobotBody {
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();
  double theta_rad = 0.0;
  Eigen::Vector2d v_F_m_s = Eigen::Vector2d::Zero();
  double omega_rad_s = 0.0;
};

struct ContactOptions {
  double robot_radius_m = 0.09;
  double robot_height_m = 0.15;
  double ball_radius_m = 0.0215;
  double restitution = 0.4;          // normal speed kept in a hull bounce
  double tangential_keep = 0.8;      // tangential speed kept
  /// Dribbler: distance from the robot centre to its front, and the half
  /// width of the zone where a ball counts as held.
  double dribbler_distance_m = 0.08;
  double dribbler_half_width_m = 0.035;
  double dribbler_max_relative_speed_m_s = 0.6;
};

struct Bounce {
  Eigen::Vector2d p_m;   // ball position at the end of the step
  Eigen::Vector2d v_m_s; // velocity after the bounce
  int robot = -1;        // index into the robots span
};

/// If the ball, moving from p0 to p1 during one step while the robots stand
/// still, enters a robot's hull, returns where it ends up after bouncing off
/// the first robot it hits (the remainder of the step continues straight
/// along the reflected velocity).
std::optional<Bounce> bounce_off_robots(const Eigen::Vector2d& p0_m, const Eigen::Vector2d& p1_m,
                                        const Eigen::Vector2d& v_m_s, std::span<const RobotBody> robots,
                                        const ContactOptions& o);

/// The ball's offset in the robot's frame when it sits at that robot's
/// dribbler and moves with it (index into robots), nullopt otherwise.
struct Dribbled {
  int robot = -1;
  Eigen::Vector2d offset_R_m = Eigen::Vector2d::Zero();
};
std::optional<Dribbled> find_dribbler_contact(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s,
                                              std::span<const RobotBody> robots, const ContactOptions& o);

/// Where a dribbled ball is when its robot is at `robot`.
Eigen::Vector2d dribbled_position(const RobotBody& robot, const Eigen::Vector2d& offset_R_m);
Eigen::Vector2d dribbled_velocity(const RobotBody& robot, const Eigen::Vector2d& offset_R_m);

/// Whether the ball at p touches some robot's hull (within margin).
bool touching_robot(const Eigen::Vector2d& p_ball_m, std::span<const RobotBody> robots, const ContactOptions& o,
                    double margin_m);

/// Whether some robot blocks the camera at p_FC from seeing a ball at p.
bool hidden_by_robot(const Eigen::Vector2d& p_ball_m, const Eigen::Vector3d& p_FC_m,
                     std::span<const RobotBody> robots, const ContactOptions& o);

}  // namespace vigil
