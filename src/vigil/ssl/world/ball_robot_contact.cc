#include "vigil/ssl/world/ball_robot_contact.h"

#include <algorithm>
#include <cmath>

namespace vigil {
namespace {

Eigen::Matrix2d rotation(double theta) {
  Eigen::Matrix2d R;
  R << std::cos(theta), -std::sin(theta), std::sin(theta), std::cos(theta);
  return R;
}

// Distance from point c to the segment a-b.
double distance_to_segment(const Eigen::Vector2d& c, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((c - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - c).norm();
}

}  // namespace

std::optional<Bounce> bounce_off_robots(const Eigen::Vector2d& p0_m, const Eigen::Vector2d& p1_m,
                                        const Eigen::Vector2d& v_m_s, std::span<const RobotBody> robots,
                                        const ContactOptions& o) {
  const double reach = o.robot_radius_m + o.ball_radius_m;
  const Eigen::Vector2d d = p1_m - p0_m;
  const double a = d.squaredNorm();
  if (a < 1e-12) return std::nullopt;
  double best_t = 2.0;
  int best = -1;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    // Solve |p0 + t d - c| = reach for the first t in [0, 1].
    const Eigen::Vector2d f = p0_m - robots[i].p_F_m;
    const double b = 2.0 * f.dot(d);
    const double c = f.squaredNorm() - reach * reach;
    if (c < 0.0) continue;  // starts inside (dribbled or a bad estimate): not a bounce
    const double disc = b * b - 4.0 * a * c;
    if (disc < 0.0) continue;
    const double t = (-b - std::sqrt(disc)) / (2.0 * a);
    if (t >= 0.0 && t <= 1.0 && t < best_t) {
      best_t = t;
      best = static_cast<int>(i);
    }
  }
  if (best < 0) return std::nullopt;
  const RobotBody& r = robots[best];
  const Eigen::Vector2d p_hit = p0_m + best_t * d;
  const Eigen::Vector2d n = (p_hit - r.p_F_m).normalized();
  const Eigen::Vector2d v_rel = v_m_s - r.v_F_m_s;
  const double vn = v_rel.dot(n);
  if (vn >= 0.0) return std::nullopt;  // moving away already
  const Eigen::Vector2d v_t = v_rel - vn * n;
  const Eigen::Vector2d v_after = r.v_F_m_s + o.tangential_keep * v_t - o.restitution * vn * n;
  // The rest of the step, at the new velocity (the step is short; the
  // deceleration over its remainder is negligible).
  const double remaining = (1.0 - best_t) * std::sqrt(a) / std::max(v_m_s.norm(), 1e-9);
  return Bounce{p_hit + v_after * remaining, v_after, best};
}

std::optional<Dribbled> find_dribbler_contact(const Eigen::Vector2d& p_m, const Eigen::Vector2d& v_m_s,
                                              std::span<const RobotBody> robots, const ContactOptions& o) {
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const RobotBody& r = robots[i];
    const Eigen::Vector2d offset = rotation(-r.theta_rad) * (p_m - r.p_F_m);
    const double front = o.dribbler_distance_m + o.ball_radius_m;
    if (offset.x() < front - 0.015 || offset.x() > front + 0.025) continue;
    if (std::abs(offset.y()) > o.dribbler_half_width_m) continue;
    if ((v_m_s - dribbled_velocity(r, offset)).norm() > o.dribbler_max_relative_speed_m_s) continue;
    return Dribbled{static_cast<int>(i), offset};
  }
  return std::nullopt;
}

Eigen::Vector2d dribbled_position(const RobotBody& robot, const Eigen::Vector2d& offset_R_m) {
  return robot.p_F_m + rotation(robot.theta_rad) * offset_R_m;
}

Eigen::Vector2d dribbled_velocity(const RobotBody& robot, const Eigen::Vector2d& offset_R_m) {
  const Eigen::Vector2d r_F = rotation(robot.theta_rad) * offset_R_m;
  return robot.v_F_m_s + robot.omega_rad_s * Eigen::Vector2d(-r_F.y(), r_F.x());
}

bool hidden_by_robot(const Eigen::Vector2d& p_ball_m, const Eigen::Vector3d& p_FC_m,
                     std::span<const RobotBody> robots, const ContactOptions& o) {
  // The line of sight from the ball centre (height r_b) towards the camera
  // is inside robot height h for a fraction f of its horizontal run; the
  // ball is hidden if that stretch passes within the robot's radius.
  const double rise = p_FC_m.z() - o.ball_radius_m;
  if (rise <= 0.0) return false;
  const double f = std::clamp((o.robot_height_m - o.ball_radius_m) / rise, 0.0, 1.0);
  const Eigen::Vector2d end = p_ball_m + f * (p_FC_m.head<2>() - p_ball_m);
  for (const RobotBody& r : robots) {
    if (distance_to_segment(r.p_F_m, p_ball_m, end) < o.robot_radius_m) return true;
  }
  return false;
}

bool touching_robot(const Eigen::Vector2d& p_ball_m, std::span<const RobotBody> robots, const ContactOptions& o,
                    double margin_m) {
  const double reach = o.robot_radius_m + o.ball_radius_m + margin_m;
  for (const RobotBody& r : robots)
    if ((r.p_F_m - p_ball_m).squaredNorm() < reach * reach) return true;
  return false;
}

}  // namespace vigil
