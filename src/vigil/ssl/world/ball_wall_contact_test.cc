#include "vigil/ssl/world/ball_wall_contact.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vigil {
namespace {

constexpr double kR = 0.0215;  // ball radius

// Division A as grSim publishes it: 12 x 9 m, 0.3 m boundary, goals 1.8 m
// wide and 0.18 m deep.
FieldWalls division_a() {
  FieldGeometry g;
  g.field_length_m = 12.0;
  g.field_width_m = 9.0;
  g.boundary_width_m = 0.3;
  g.goal_width_m = 1.8;
  g.goal_depth_m = 0.18;
  return walls_from_geometry(g, FieldWalls{});
}

WallOptions wall_options() {
  WallOptions o;
  o.restitution = 0.5;
  o.tangential_keep = 0.6;
  o.hop_per_speed = 0.25;
  return o;
}

void make_known(FieldWalls& w, int k) { w.walls[k].state = WallState::kKnown; }

TEST(FieldWalls, TellWhetherAPointIsInsideTheFieldLines) {
  const FieldWalls w = division_a();
  EXPECT_DOUBLE_EQ(w.half_width_m, 4.5);
  EXPECT_TRUE(inside_field_lines(w, Eigen::Vector2d(5.69, -4.19), 0.3));
  EXPECT_FALSE(inside_field_lines(w, Eigen::Vector2d(5.71, 0.0), 0.3));   // 0.29 m inside the goal line
  EXPECT_FALSE(inside_field_lines(w, Eigen::Vector2d(0.0, -4.21), 0.3));  // 0.29 m inside the touch line
  EXPECT_TRUE(inside_field_lines(w, Eigen::Vector2d(-6.0, 4.5), 0.0));
  EXPECT_FALSE(inside_field_lines(FieldWalls{}, Eigen::Vector2d::Zero(), 0.0)) << "walls never set";
}

TEST(FieldWalls, StandWhereTheGeometryPutsThem) {
  const FieldWalls w = division_a();
  EXPECT_DOUBLE_EQ(w.walls[0].face_m, 6.3);
  EXPECT_DOUBLE_EQ(w.walls[1].face_m, 6.3);
  EXPECT_DOUBLE_EQ(w.walls[2].face_m, 4.8);
  EXPECT_DOUBLE_EQ(w.walls[3].face_m, 4.8);
  EXPECT_DOUBLE_EQ(w.walls[4].face_m, 6.18);
  EXPECT_TRUE(w.walls[4].goal);
  for (const FieldWalls::Wall& k : w.walls) EXPECT_EQ(k.state, WallState::kPresumed);
}

TEST(FieldWalls, TheGoalsBackStopsOnlyWhatIsInFrontOfIt) {
  const FieldWalls w = division_a();
  EXPECT_EQ(wall_ahead(w, Eigen::Vector2d(5.0, 0.3), 0, +1.0), 4);   // into the goal
  EXPECT_EQ(wall_ahead(w, Eigen::Vector2d(-5.0, 0.3), 0, -1.0), 5);
  EXPECT_EQ(wall_ahead(w, Eigen::Vector2d(5.0, 1.2), 0, +1.0), 0);   // beside it
  EXPECT_EQ(wall_ahead(w, Eigen::Vector2d(6.4, 0.3), 0, +1.0), 0);   // behind it
  EXPECT_EQ(wall_ahead(w, Eigen::Vector2d(5.0, 0.3), 1, +1.0), 2);
  EXPECT_EQ(wall_ahead(w, Eigen::Vector2d(5.0, 0.3), 1, -1.0), 3);
}

TEST(FieldWalls, ABallSeenBeyondAPresumedWallMakesItUnknown) {
  FieldWalls w = division_a();
  note_ball_seen(w, Eigen::Vector2d(6.28, 2.0), kR);  // pressed against it: still there
  EXPECT_EQ(w.walls[0].state, WallState::kPresumed);
  note_ball_seen(w, Eigen::Vector2d(6.45, 2.0), kR);  // grSim's end walls stand at 6.6 m
  EXPECT_EQ(w.walls[0].state, WallState::kUnknown);
  EXPECT_DOUBLE_EQ(w.walls[0].farthest_m, 6.45);
  EXPECT_EQ(w.walls[1].state, WallState::kPresumed);
  EXPECT_EQ(w.walls[2].state, WallState::kPresumed);
}

TEST(FieldWalls, ABallBeyondAKnownWallShowsItWasLearnedWrong) {
  FieldWalls w = division_a();
  confirm_wall(w, 2, Eigen::Vector2d(1.0, 4.7785), kR);
  EXPECT_NEAR(w.walls[2].face_m, 4.8, 1e-12);
  note_ball_seen(w, Eigen::Vector2d(1.0, 4.79), kR);  // pressed against it
  EXPECT_EQ(w.walls[2].state, WallState::kKnown);
  note_ball_seen(w, Eigen::Vector2d(1.0, 4.86), kR);  // rolled past it
  EXPECT_EQ(w.walls[2].state, WallState::kUnknown);
  EXPECT_DOUBLE_EQ(w.walls[2].farthest_m, 4.86);
}

TEST(FieldWalls, ABallFarOutsideAWallSaysNothingOfIt) {
  FieldWalls w = division_a();
  confirm_wall(w, 2, Eigen::Vector2d(1.0, 4.7785), kR);
  note_ball_seen(w, Eigen::Vector2d(1.0, 5.5), kR);  // flew over it, or was carried
  EXPECT_EQ(w.walls[2].state, WallState::kKnown);
  note_ball_seen(w, Eigen::Vector2d(6.9, 1.5), kR);  // far beyond the presumed +x wall (6.3 m)
  EXPECT_EQ(w.walls[0].state, WallState::kPresumed);
  EXPECT_LT(w.walls[0].farthest_m, 6.9);
}

TEST(FieldWalls, LearnedWallsOutliveAGeometryPacketOfTheSameField) {
  FieldWalls w = division_a();
  confirm_wall(w, 0, Eigen::Vector2d(6.5785, 1.0), kR);
  note_ball_seen(w, Eigen::Vector2d(-6.45, 1.0), kR);
  FieldGeometry g;
  g.boundary_width_m = 0.3;
  const FieldWalls again = walls_from_geometry(g, w);
  EXPECT_EQ(again.walls[0].state, WallState::kKnown);
  EXPECT_NEAR(again.walls[0].face_m, 6.6, 1e-12);
  EXPECT_EQ(again.walls[1].state, WallState::kUnknown);
  g.field_length_m = 9.0;  // another field (Division B): start over
  const FieldWalls other = walls_from_geometry(g, w);
  EXPECT_EQ(other.walls[0].state, WallState::kPresumed);
  EXPECT_DOUBLE_EQ(other.walls[0].face_m, 4.8);
  g.field_length_m = 12.0;  // the same length, another width: another field too
  g.field_width_m = 6.0;
  const FieldWalls narrower = walls_from_geometry(g, w);
  EXPECT_EQ(narrower.walls[0].state, WallState::kPresumed);
}

TEST(WallBounce, AKnownWallReflectsTheBallWithTheModelsLosses) {
  FieldWalls w = division_a();
  make_known(w, 0);
  const WallOptions o = wall_options();
  // 3 m/s into the +x wall at an angle, from 3 cm short of the contact
  // plane (6.3 - r): contact after 0.01 s.
  const Eigen::Vector2d p0(6.3 - kR - 0.03, 1.0), v0(3.0, 1.0);
  const auto b = bounce_off_walls(w, p0, v0, 10.0, 10.0 + 1.0 / 60.0, kR, o);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->wall, 0);
  EXPECT_NEAR(b->t_contact_s, 10.01, 1e-9);
  EXPECT_NEAR(b->p_contact_m.x(), 6.3 - kR, 1e-9);
  EXPECT_NEAR(b->p_contact_m.y(), 1.01, 1e-9);
  EXPECT_NEAR(b->normal_speed_m_s, 3.0, 1e-12);
  EXPECT_NEAR(b->v_out_m_s.x(), -1.5, 1e-12);
  EXPECT_NEAR(b->v_out_m_s.y(), 0.6, 1e-12);
  EXPECT_NEAR(b->hop_vz_m_s, 0.75, 1e-12);
  EXPECT_TRUE(b->normal.isApprox(Eigen::Vector2d(-1.0, 0.0)));
  const Eigen::Vector2d later = position_after(*b, 10.02);
  EXPECT_NEAR(later.x(), 6.3 - kR - 0.015, 1e-9);
}

TEST(WallBounce, NothingBouncesOffAWallThatIsOnlyPresumed) {
  const FieldWalls w = division_a();
  const auto b = bounce_off_walls(w, Eigen::Vector2d(6.25, 1.0), Eigen::Vector2d(3.0, 0.0), 0.0, 0.1, kR, wall_options());
  EXPECT_FALSE(b.has_value()) << "grSim's presumed end walls stand 0.3 m further out";
}

TEST(WallBounce, AGoalsBackStopsABallInTheGoalOnly) {
  FieldWalls w = division_a();
  make_known(w, 4);
  make_known(w, 0);
  const WallOptions o = wall_options();
  const auto in_goal = bounce_off_walls(w, Eigen::Vector2d(6.1, 0.2), Eigen::Vector2d(2.0, 0.0), 0.0, 0.1, kR, o);
  ASSERT_TRUE(in_goal.has_value());
  EXPECT_EQ(in_goal->wall, 4);
  EXPECT_NEAR(in_goal->p_contact_m.x(), 6.18 - kR, 1e-9);
  const auto beside = bounce_off_walls(w, Eigen::Vector2d(6.1, 1.5), Eigen::Vector2d(2.0, 0.0), 0.0, 0.2, kR, o);
  ASSERT_TRUE(beside.has_value());
  EXPECT_EQ(beside->wall, 0);
}

// A ball rolling along a known wall, or resting against it, has a little
// velocity towards it from noise alone: no bounce (each would cost it 40 %
// of its speed along the wall and restart its slide).
TEST(WallBounce, ABallRollingAlongAWallOrRestingAgainstItDoesNotBounce) {
  FieldWalls w = division_a();
  make_known(w, 2);
  const WallOptions o = wall_options();
  const Eigen::Vector2d against(1.0, 4.8 - kR - 0.001);
  EXPECT_FALSE(bounce_off_walls(w, against, Eigen::Vector2d(2.0, 0.02), 0.0, 1.0 / 60.0, kR, o));
  EXPECT_FALSE(bounce_off_walls(w, against, Eigen::Vector2d(0.0, 0.01), 0.0, 1.0 / 60.0, kR, o));
  EXPECT_TRUE(bounce_off_walls(w, against, Eigen::Vector2d(2.0, 0.5), 0.0, 1.0 / 60.0, kR, o));
  const double nan = std::nan("");
  EXPECT_FALSE(bounce_off_walls(w, against, Eigen::Vector2d(nan, 1.0), 0.0, 1.0 / 60.0, kR, o));
  EXPECT_FALSE(bounce_off_frontier(w, against, Eigen::Vector2d(0.0, nan), 0.0, against, 0.1, kR, std::nullopt, o));
}

TEST(WallBounce, ABallLeavingTheWallOrAlreadyBehindItDoesNotBounce) {
  FieldWalls w = division_a();
  make_known(w, 0);
  const WallOptions o = wall_options();
  EXPECT_FALSE(bounce_off_walls(w, Eigen::Vector2d(6.27, 1.0), Eigen::Vector2d(-2.0, 0.0), 0.0, 0.1, kR, o));
  EXPECT_FALSE(bounce_off_walls(w, Eigen::Vector2d(6.5, 1.0), Eigen::Vector2d(2.0, 0.0), 0.0, 0.1, kR, o));
  WallOptions off = o;
  off.enabled = false;
  EXPECT_FALSE(bounce_off_walls(w, Eigen::Vector2d(6.2, 1.0), Eigen::Vector2d(3.0, 0.0), 0.0, 0.1, kR, off));
}

// A pass rolls towards grSim's +x wall, which the geometry puts at 6.3 m but
// stands at 6.6 m: the ball was seen at 6.577 m, so the wall is unknown, and
// the next sighting is short of where it would have rolled. It came back.
// (The passes capture at 20.13 s; its camera 0 stands at (3, 2.25, 4) m.
// The sighting is the ground projection of the ball 13 mm up in its hop.)
TEST(WallBounce, ABallComingBackFromTheFrontierOfAnUnknownWallBouncedThere) {
  FieldWalls w = division_a();
  const Eigen::Vector2d p_last(6.577, 1.183), v(3.43, 0.51);
  note_ball_seen(w, p_last, kR);
  ASSERT_EQ(w.walls[0].state, WallState::kUnknown);
  const WallOptions o = wall_options();
  const double t_last = 20.1167, t = 20.1333;
  const Eigen::Vector2d seen(6.5775, 1.186);
  const auto b = bounce_off_frontier(w, p_last, v, t_last, seen, t, kR, Eigen::Vector3d(3.0, 2.25, 4.0), o);
  ASSERT_TRUE(b.has_value());
  EXPECT_EQ(b->wall, 0);
  EXPECT_GE(b->t_contact_s, t_last);
  EXPECT_LE(b->t_contact_s, t);
  EXPECT_NEAR(b->v_out_m_s.x(), -1.715, 1e-9);
  // Taken for a rolling ball, the sighting puts the wall further out: the
  // hop's projection lies outward of the ball.
  const auto rolling = bounce_off_frontier(w, p_last, v, t_last, seen, t, kR, std::nullopt, o);
  ASSERT_TRUE(rolling.has_value());
  EXPECT_GT(rolling->p_contact_m.x(), b->p_contact_m.x() + 0.003);
  confirm_wall(w, b->wall, b->p_contact_m, kR);
  EXPECT_NEAR(w.walls[0].face_m, 6.6, 0.012) << "grSim's wall";
  EXPECT_EQ(w.walls[0].state, WallState::kKnown);
  // Now known, the next ball is predicted to bounce there.
  EXPECT_TRUE(bounce_off_walls(w, Eigen::Vector2d(6.55, 0.0), Eigen::Vector2d(3.0, 0.0), 0.0, 0.02, kR, o));
}

TEST(WallBounce, ABallThatSlowsDownOrStopsShortOfTheFrontierDidNotHitIt) {
  FieldWalls w = division_a();
  note_ball_seen(w, Eigen::Vector2d(6.5, 1.0), kR);  // the frontier: 6.5 m
  const WallOptions o = wall_options();
  // A little short of the straight path (friction, noise): no bounce.
  EXPECT_FALSE(bounce_off_frontier(w, Eigen::Vector2d(6.47, 1.0), Eigen::Vector2d(3.0, 0.0), 0.0,
                                   Eigen::Vector2d(6.51, 1.0), 1.0 / 60.0, kR, std::nullopt, o));
  // Not yet at the frontier: whatever slowed it, it was not the wall.
  EXPECT_FALSE(bounce_off_frontier(w, Eigen::Vector2d(6.40, 1.0), Eigen::Vector2d(3.0, 0.0), 0.0,
                                   Eigen::Vector2d(6.41, 1.0), 1.0 / 60.0, kR, std::nullopt, o));
  // Far from the frontier (a robot stopped it in the field): no bounce.
  EXPECT_FALSE(bounce_off_frontier(w, Eigen::Vector2d(5.5, 1.0), Eigen::Vector2d(3.0, 0.0), 0.0,
                                   Eigen::Vector2d(5.45, 1.0), 1.0 / 60.0, kR, std::nullopt, o));
  // Too slow to have come from the wall.
  EXPECT_FALSE(bounce_off_frontier(w, Eigen::Vector2d(6.49, 1.0), Eigen::Vector2d(0.2, 0.0), 0.0,
                                   Eigen::Vector2d(6.40, 1.0), 0.5, kR, std::nullopt, o));
}

// Property: a wall never adds speed, the contact lies on the contact plane,
// and the ball leaves into the field.
TEST(WallBounce, NeverAddsSpeedAndAlwaysLeavesIntoTheField) {
  FieldWalls w = division_a();
  for (int k = 0; k < 6; ++k) make_known(w, k);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> x(-6.25, 6.25), y(-4.75, 4.75), v(-6.0, 6.0), keep(0.0, 1.0);
  int bounces = 0;
  for (int i = 0; i < 20000; ++i) {
    WallOptions o = wall_options();
    o.restitution = keep(rng);
    o.tangential_keep = keep(rng);
    const Eigen::Vector2d p0(x(rng), y(rng)), v0(v(rng), v(rng));
    const auto b = bounce_off_walls(w, p0, v0, 0.0, 0.5, kR, o);
    if (!b) continue;
    ++bounces;
    EXPECT_LE(b->v_out_m_s.norm(), v0.norm() + 1e-12);
    EXPECT_GE(b->v_out_m_s.dot(b->normal), -1e-12);
    EXPECT_GT(b->normal_speed_m_s, 0.0);
    const FieldWalls::Wall& wall = w.walls[b->wall];
    EXPECT_NEAR(wall.side * b->p_contact_m[wall.axis], wall.face_m - kR, 1e-9);
    EXPECT_GE(b->t_contact_s, 0.0);
    EXPECT_LE(b->t_contact_s, 0.5);
  }
  EXPECT_GT(bounces, 1000);
}

}  // namespace
}  // namespace vigil
