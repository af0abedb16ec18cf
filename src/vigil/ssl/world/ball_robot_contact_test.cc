#include "vigil/ssl/world/ball_robot_contact.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace vigil {
namespace {

// Defaults written out: robot radius 0.09 m, height 0.15 m, ball radius
// 0.0215 m, restitution 0.4, tangential_keep 0.8, dribbler at 0.08 m with
// half width 0.035 m.
ContactOptions contact_options() {
  ContactOptions o;
  o.robot_radius_m = 0.09;
  o.robot_height_m = 0.15;
  o.ball_radius_m = 0.0215;
  o.restitution = 0.4;
  o.tangential_keep = 0.8;
  o.dribbler_distance_m = 0.08;
  o.dribbler_half_width_m = 0.035;
  o.dribbler_max_relative_speed_m_s = 0.6;
  return o;
}
constexpr double kReach = 0.09 + 0.0215;  // centre distance at contact

RobotBody robot(double x, double y, double theta = 0.0, Eigen::Vector2d v = Eigen::Vector2d::Zero(),
                double omega = 0.0) {
  return RobotBody{Eigen::Vector2d(x, y), theta, v, omega};
}

// --- bounces --------------------------------------------------------------------

TEST(Bounce, HeadOnReversesNormalVelocityTimesRestitution) {
  // 3 m/s along x, one 1/60 s step of 0.05 m from x = -0.14 to -0.09; the
  // hull is reached at x = -0.1115, i.e. after 0.0285 m (t = 0.57).
  const std::vector<RobotBody> robots = {robot(0.0, 0.0)};
  const auto b = bounce_off_robots({-0.14, 0.0}, {-0.09, 0.0}, {3.0, 0.0}, robots, contact_options());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->robot, 0);
  EXPECT_NEAR(b->v_m_s.x(), -0.4 * 3.0, 1e-12);
  EXPECT_NEAR(b->v_m_s.y(), 0.0, 1e-12);
  // The remaining 0.0215 m of the step take 0.0215 / 3 s, spent going
  // back at 1.2 m/s.
  EXPECT_NEAR(b->p_m.x(), -kReach - 1.2 * 0.0215 / 3.0, 1e-12);
  EXPECT_NEAR(b->p_m.y(), 0.0, 1e-12);
}

TEST(Bounce, GlancingKeepsTangentialTimesTangentialKeep) {
  // Moving along y = 0.06 at 2 m/s: contact at x = -sqrt(reach^2 - 0.06^2),
  // normal n = (x_hit, 0.06) / reach, tangent t = (-n_y, n_x).
  const double y0 = 0.06;
  const double x_hit = -std::sqrt(kReach * kReach - y0 * y0);
  const Eigen::Vector2d n(x_hit / kReach, y0 / kReach), t(-n.y(), n.x());
  const Eigen::Vector2d v(2.0, 0.0);
  const std::vector<RobotBody> robots = {robot(0.0, 0.0)};
  const auto b = bounce_off_robots({-0.2, y0}, {-0.05, y0}, v, robots, contact_options());
  ASSERT_TRUE(b);
  const double vn = 2.0 * n.x(), vt = 2.0 * t.x();  // v . n, v . t
  ASSERT_LT(vn, 0.0);
  EXPECT_NEAR(b->v_m_s.dot(n), -0.4 * vn, 1e-12);
  EXPECT_NEAR(b->v_m_s.dot(t), 0.8 * vt, 1e-12);
  // The end point lies on the reflected ray from the contact point.
  const Eigen::Vector2d p_hit(x_hit, y0);
  const Eigen::Vector2d along = b->p_m - p_hit;
  EXPECT_NEAR(along.x() * b->v_m_s.y() - along.y() * b->v_m_s.x(), 0.0, 1e-12);
  EXPECT_GT(along.dot(b->v_m_s), 0.0);
  // ... as far as the rest of the step (0.15 m - distance to contact) at
  // 2 m/s allows.
  const double rest_s = (0.15 - (x_hit + 0.2)) / 2.0;
  EXPECT_NEAR(along.norm(), b->v_m_s.norm() * rest_s, 1e-12);
}

TEST(Bounce, MovingRobotBouncesInItsOwnFrame) {
  // Ball at 2 m/s into a robot coming at it at 1 m/s: relative speed 3,
  // after the bounce 1.2 relative, i.e. -1 - 1.2 = -2.2 m/s in the field.
  const std::vector<RobotBody> robots = {robot(0.0, 0.0, 0.0, {-1.0, 0.0})};
  const auto b = bounce_off_robots({-0.14, 0.0}, {-0.14 + 2.0 / 60, 0.0}, {2.0, 0.0}, robots, contact_options());
  ASSERT_TRUE(b);
  EXPECT_NEAR(b->v_m_s.x(), -2.2, 1e-12);
  EXPECT_NEAR(b->v_m_s.y(), 0.0, 1e-12);
}

TEST(Bounce, NoBounceWhenMovingAway) {
  const ContactOptions o = contact_options();
  // The path enters the hull, but the robot runs away faster than the
  // ball follows: relative velocity points out of the hull.
  std::vector<RobotBody> robots = {robot(0.2, 0.0, 0.0, {2.0, 0.0})};
  EXPECT_FALSE(bounce_off_robots({0.0, 0.0}, {0.1, 0.0}, {1.0, 0.0}, robots, o));
  // A ball leaving a robot it is next to.
  robots = {robot(0.0, 0.0)};
  EXPECT_FALSE(bounce_off_robots({-0.15, 0.0}, {-0.2, 0.0}, {-3.0, 0.0}, robots, o));
}

TEST(Bounce, NoBounceWithoutContact) {
  const ContactOptions o = contact_options();
  const std::vector<RobotBody> robots = {robot(0.0, 0.0)};
  EXPECT_FALSE(bounce_off_robots({-0.3, 0.0}, {-0.2, 0.0}, {6.0, 0.0}, robots, o)) << "stops short";
  EXPECT_FALSE(bounce_off_robots({-0.3, 0.12}, {0.3, 0.12}, {6.0, 0.0}, robots, o)) << "passes beside";
  EXPECT_FALSE(bounce_off_robots({-0.1, 0.0}, {0.0, 0.0}, {6.0, 0.0}, robots, o)) << "starts inside";
  EXPECT_FALSE(bounce_off_robots({-0.2, 0.0}, {-0.2, 0.0}, {0.0, 0.0}, robots, o)) << "does not move";
}

TEST(Bounce, FirstRobotOnThePathIsHit) {
  const std::vector<RobotBody> robots = {robot(0.5, 0.0), robot(0.25, 0.0), robot(-0.5, 0.0)};
  const auto b = bounce_off_robots({0.0, 0.0}, {0.6, 0.0}, {6.0, 0.0}, robots, contact_options());
  ASSERT_TRUE(b);
  EXPECT_EQ(b->robot, 1);
  EXPECT_NEAR(b->v_m_s.x(), -2.4, 1e-12);
}

// --- dribbling --------------------------------------------------------------------

TEST(Dribbling, PositionAndVelocityOfRotatingRobot) {
  const double theta = 0.7, omega = 2.0;
  const RobotBody r = robot(1.0, 2.0, theta, {0.5, -0.2}, omega);
  const Eigen::Vector2d offset(0.1015, 0.01);
  // r_F = R(theta) offset; v = v_robot + omega z x r_F = v + omega (-r_y, r_x).
  const double c = std::cos(theta), s = std::sin(theta);
  const Eigen::Vector2d r_F(c * 0.1015 - s * 0.01, s * 0.1015 + c * 0.01);
  const Eigen::Vector2d p = dribbled_position(r, offset);
  EXPECT_NEAR(p.x(), 1.0 + r_F.x(), 1e-15);
  EXPECT_NEAR(p.y(), 2.0 + r_F.y(), 1e-15);
  const Eigen::Vector2d v = dribbled_velocity(r, offset);
  EXPECT_NEAR(v.x(), 0.5 - omega * r_F.y(), 1e-15);
  EXPECT_NEAR(v.y(), -0.2 + omega * r_F.x(), 1e-15);
  // Pure rotation: speed omega |r|, perpendicular to r.
  const RobotBody spin = robot(0.0, 0.0, theta, Eigen::Vector2d::Zero(), omega);
  EXPECT_NEAR(dribbled_velocity(spin, offset).norm(), omega * offset.norm(), 1e-15);
  EXPECT_NEAR(dribbled_velocity(spin, offset).dot(r_F), 0.0, 1e-15);
}

TEST(Dribbling, VelocityIsTheDerivativeOfPosition) {
  // Central difference of the position of a ball held by a robot moving
  // and turning at constant rates.
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector2d p(3 * u(rng), 3 * u(rng)), v(2 * u(rng), 2 * u(rng)), off(0.1 + 0.01 * u(rng), 0.03 * u(rng));
    const double theta = 3.0 * u(rng), omega = 8.0 * u(rng), h = 1e-6;
    auto at = [&](double t) { return dribbled_position(robot(p.x() + v.x() * t, p.y() + v.y() * t, theta + omega * t), off); };
    const Eigen::Vector2d numeric = (at(h) - at(-h)) / (2 * h);
    EXPECT_LT((numeric - dribbled_velocity(robot(p.x(), p.y(), theta, v, omega), off)).norm(), 1e-7);
  }
}

TEST(Dribbling, BallAtTheFrontMovingWithTheRobotIsHeld) {
  const ContactOptions o = contact_options();
  const std::vector<RobotBody> robots = {robot(-2.0, 0.0), robot(1.0, 1.0, 2.5, {0.3, 0.4}, 1.5)};
  const Eigen::Vector2d offset(0.08 + 0.0215, -0.02);
  const Eigen::Vector2d p = dribbled_position(robots[1], offset);
  const auto d = find_dribbler_contact(p, dribbled_velocity(robots[1], offset), robots, o);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->robot, 1);
  EXPECT_NEAR(d->offset_R_m.x(), offset.x(), 1e-12);
  EXPECT_NEAR(d->offset_R_m.y(), offset.y(), 1e-12);
}

TEST(Dribbling, BallBehindBesideOrFasterIsNotHeld) {
  const ContactOptions o = contact_options();
  const std::vector<RobotBody> robots = {robot(0.0, 0.0, 0.4)};  // any heading
  auto held = [&](Eigen::Vector2d offset, Eigen::Vector2d v_extra) {
    const Eigen::Vector2d p = dribbled_position(robots[0], offset);
    return find_dribbler_contact(p, dribbled_velocity(robots[0], offset) + v_extra, robots, o).has_value();
  };
  EXPECT_TRUE(held({0.1015, 0.0}, {0.0, 0.0}));
  EXPECT_TRUE(held({0.1015, 0.03}, {0.5, 0.0}));
  EXPECT_FALSE(held({-0.1015, 0.0}, {0.0, 0.0})) << "behind";
  EXPECT_FALSE(held({0.1015, 0.05}, {0.0, 0.0})) << "beside the dribbler";
  EXPECT_FALSE(held({0.2, 0.0}, {0.0, 0.0})) << "in front, not touching";
  EXPECT_FALSE(held({0.1015, 0.0}, {0.0, 0.7})) << "rolling past";
}

// --- occlusion --------------------------------------------------------------------

// A robot at (1, 0) seen by a camera at (-4, 0, 4). The line of sight from
// a ball at (x, 0) rises 4 - 0.0215 over 4 + x horizontally; at the robot's
// far edge x = 1.09 its height is 0.0215 + (x - 1.09) / (4 + x) * 3.9785.
double sight_height_at_far_edge(double x) { return 0.0215 + (x - 1.09) / (4.0 + x) * 3.9785; }

TEST(Occlusion, BallRightBehindARobotIsHidden) {
  const std::vector<RobotBody> robots = {robot(1.0, 0.0)};
  const Eigen::Vector3d cam(-4.0, 0.0, 4.0);
  // 0.13 m behind the centre: 0.0525 m high at the far edge, under 0.15.
  ASSERT_LT(sight_height_at_far_edge(1.13), 0.15);
  EXPECT_TRUE(hidden_by_robot({1.13, 0.0}, cam, robots, contact_options()));
  EXPECT_TRUE(hidden_by_robot({1.13, 0.05}, cam, robots, contact_options())) << "slightly off the axis";
  // 0.3 m behind: 0.179 m high at the far edge, so it passes over the robot.
  ASSERT_GT(sight_height_at_far_edge(1.30), 0.15);
  EXPECT_FALSE(hidden_by_robot({1.30, 0.0}, cam, robots, contact_options()));
}

TEST(Occlusion, BallInFrontOrBesideARobotIsVisible) {
  const std::vector<RobotBody> robots = {robot(1.0, 0.0)};
  const Eigen::Vector3d cam(-4.0, 0.0, 4.0);
  EXPECT_FALSE(hidden_by_robot({0.8, 0.0}, cam, robots, contact_options())) << "between camera and robot";
  EXPECT_FALSE(hidden_by_robot({1.13, 0.2}, cam, robots, contact_options())) << "beside";
  EXPECT_FALSE(hidden_by_robot({1.0, 0.3}, cam, robots, contact_options())) << "beside";
  // Straight under the camera: looking down, nothing is in the way.
  EXPECT_FALSE(hidden_by_robot({1.13, 0.0}, {1.13, 0.0, 4.0}, robots, contact_options()));
  // A camera at or below the ball centre sees nothing by this model.
  EXPECT_FALSE(hidden_by_robot({1.13, 0.0}, {-4.0, 0.0, 0.0215}, robots, contact_options()));
}

TEST(Occlusion, AnyOfSeveralRobotsCanHide) {
  const std::vector<RobotBody> robots = {robot(-3.0, 2.0), robot(1.0, 0.0)};
  EXPECT_TRUE(hidden_by_robot({1.13, 0.0}, {-4.0, 0.0, 4.0}, robots, contact_options()));
  EXPECT_FALSE(hidden_by_robot({1.13, 0.0}, {-4.0, 0.0, 4.0}, std::span(robots).first(1), contact_options()));
}

TEST(OcclusionProperty, MatchesBruteForceLineOfSightThroughCylinder) {
  // March along the 3D segment from the ball centre to the camera: hidden
  // when some point on it is inside the robot's cylinder. Configurations
  // within 2 mm of grazing are skipped.
  const ContactOptions o = contact_options();
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-1.0, 1.0), h(0.05, 5.0);
  int hidden = 0, visible = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector2d ball(u(rng), u(rng));
    const Eigen::Vector3d cam(6.0 * u(rng), 4.5 * u(rng), h(rng));
    const RobotBody r = robot(ball.x() + 0.4 * u(rng), ball.y() + 0.4 * u(rng));
    if ((r.p_F_m - ball).norm() < kReach) continue;  // ball inside the robot
    const Eigen::Vector3d b3(ball.x(), ball.y(), 0.0215);
    double margin = 1e9;  // min over the segment of how far outside the cylinder
    for (int k = 0; k <= 20000; ++k) {
      const Eigen::Vector3d q = b3 + (k / 20000.0) * (cam - b3);
      const double radial = (q.head<2>() - r.p_F_m).norm() - 0.09, above = q.z() - 0.15;
      margin = std::min(margin, std::max(radial, above));
    }
    if (std::abs(margin) < 0.002) continue;
    const std::vector<RobotBody> one = {r};
    const bool want = margin < 0.0;
    EXPECT_EQ(hidden_by_robot(ball, cam, one, o), want)
        << "ball " << ball.transpose() << " camera " << cam.transpose() << " robot " << r.p_F_m.transpose();
    (want ? hidden : visible)++;
  }
  EXPECT_GT(hidden, 100);
  EXPECT_GT(visible, 100);
}

TEST(BallRobotContact, TouchingMeansWithinHullPlusBallPlusMargin) {
  ContactOptions o;
  RobotBody robot;
  robot.p_F_m = Eigen::Vector2d(1.0, 1.0);
  const std::vector<RobotBody> robots{robot};
  const double touch = o.robot_radius_m + o.ball_radius_m;
  EXPECT_TRUE(touching_robot(Eigen::Vector2d(1.0 + touch - 0.001, 1.0), robots, o, 0.0));
  EXPECT_FALSE(touching_robot(Eigen::Vector2d(1.0 + touch + 0.001, 1.0), robots, o, 0.0));
  EXPECT_TRUE(touching_robot(Eigen::Vector2d(1.0, 1.0 + touch + 0.015), robots, o, 0.02));
  EXPECT_FALSE(touching_robot(Eigen::Vector2d(1.0, 1.0 + touch + 0.025), robots, o, 0.02));
  EXPECT_FALSE(touching_robot(Eigen::Vector2d(1.0, 1.0), {}, o, 0.02));
}

}  // namespace
}  // namespace vigil
