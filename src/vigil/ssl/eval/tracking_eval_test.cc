// The continuity, loss and identity figures of the evaluator on hand-made
// truth and tracker outputs whose answers are counted by hand in each test.
#include "vigil/ssl/eval/tracking_eval.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <optional>

namespace vigil {
namespace {

// Truth rows of a ball at t_k = k * dt, positions from p(k).
template <typename P>
GroundTruth ball_truth(int rows, double dt, P p) {
  GroundTruth g;
  for (int k = 0; k < rows; ++k) {
    BallTruth b;
    b.frame_number = static_cast<std::uint32_t>(k);
    b.t_s = k * dt;
    b.p_m << p(k), 0.0;
    g.balls.push_back(b);
  }
  return g;
}

// A world at t whose primary ball (if any) has this track id and position.
WorldState with_ball(double t, std::optional<std::pair<std::uint32_t, Eigen::Vector2d>> ball) {
  WorldState w;
  w.t_s = t;
  if (ball) {
    BallEstimate b;
    b.track_id = ball->first;
    b.p_F_m << ball->second, 0.0;
    w.balls.push_back(b);
  }
  return w;
}

TEST(TrackingEvalContinuity, CountsAnIdChangeAndADropoutButNotTheRecovery) {
  // 11 instants 0.1 s apart, the ball rolling 1 cm per instant. The primary
  // is track 1 up to 0.3 s, track 2 from 0.4 s (one id change), absent at
  // 0.7 s (one dropout), track 2 again from 0.8 s (a recovery, no break).
  // 10 pairs of continuous instants: 1.0 s, so 2 breaks = 120 per minute.
  const GroundTruth truth = ball_truth(11, 0.1, [](int k) { return 0.01 * k; });
  TrackingEvaluator eval(truth);
  for (int k = 0; k <= 10; ++k) {
    const double t = k * 0.1;
    const Eigen::Vector2d at_truth(0.01 * k, 0.0);
    if (k == 7) eval.add(with_ball(t, std::nullopt));
    else eval.add(with_ball(t, std::make_pair(k < 4 ? 1u : 2u, at_truth)));
  }
  const EvalReport r = eval.finish();
  EXPECT_EQ(r.continuity.id_changes, 1u);
  EXPECT_EQ(r.continuity.dropouts, 1u);
  EXPECT_EQ(r.continuity.breaks(), 2u);
  EXPECT_NEAR(r.continuity.continuous_s, 1.0, 1e-9);
  EXPECT_NEAR(r.continuity.breaks_per_minute(), 120.0, 1e-6);
  // The dropout is also a loss of 0.1 s (absent at 0.7, within at 0.8).
  EXPECT_EQ(r.reacquisition.losses, 1u);
  ASSERT_EQ(r.reacquisition.all_s.n, 1u);
  EXPECT_NEAR(r.reacquisition.all_s.max, 0.1, 1e-9);
}

TEST(TrackingEvalContinuity, ANewTrackAfterAPlacementIsNoBreakAndItsLossIsMarked) {
  // The truth ball is placed 2 m away between 0.4 s and 0.5 s. With a 0.05 s
  // grace only the pair (0.4, 0.5) of the 9 is not continuous: 0.8 s remain. The
  // tracker stays on the old spot (track 1) at 0.5 and 0.6 and picks the
  // ball up as track 2 at 0.7: that id change (0.6 -> 0.7) is between
  // continuous instants, so it is one break; the loss begins at the
  // placement (0.5) and lasts until 0.7, 0.2 s.
  const GroundTruth truth = ball_truth(10, 0.1, [](int k) { return k < 5 ? 0.0 : 2.0; });
  EvalOptions o;
  o.placement_grace_s = 0.05;
  TrackingEvaluator eval(truth, o);
  for (int k = 0; k < 10; ++k) {
    const bool old_spot = k < 7;
    eval.add(with_ball(k * 0.1, std::make_pair(old_spot ? 1u : 2u, Eigen::Vector2d(old_spot ? 0.0 : 2.0, 0.0))));
  }
  const EvalReport r = eval.finish();
  EXPECT_EQ(r.placements, 1u);
  EXPECT_NEAR(r.continuity.continuous_s, 0.8, 1e-9);
  EXPECT_EQ(r.continuity.id_changes, 1u);
  EXPECT_EQ(r.continuity.dropouts, 0u);
  EXPECT_EQ(r.reacquisition.losses, 1u);
  EXPECT_EQ(r.reacquisition.at_placements, 1u);
  ASSERT_EQ(r.reacquisition.all_s.n, 1u);
  EXPECT_NEAR(r.reacquisition.all_s.mean, 0.2, 1e-9);
  EXPECT_EQ(r.reacquisition.without_placements_s.n, 0u);
}

TEST(TrackingEvalReacquisition, DurationsOfKnownLossesAndOneNeverRecovered) {
  // A ball lying at the origin, 101 instants 10 ms apart (0 .. 1 s).
  //   [0, 0.05)     no ball yet: the first acquisition, at 0.05 s, is no loss
  //   [0.20, 0.35)  the primary 0.3 m away: a loss of 0.15 s
  //   [0.60, 0.65)  no ball: a loss of 0.05 s
  //   [0.95, 1.0]   0.3 m away until the end: a loss never recovered
  // Ended losses {0.05, 0.15}: mean 0.1, max 0.15, p95 at position 0.95:
  // 0.05 + 0.95 * 0.1 = 0.145.
  const GroundTruth truth = ball_truth(101, 0.01, [](int) { return 0.0; });
  TrackingEvaluator eval(truth);
  for (int k = 0; k <= 100; ++k) {
    const double t = k * 0.01;
    if (k < 5 || (k >= 60 && k < 65)) {
      eval.add(with_ball(t, std::nullopt));
      continue;
    }
    const bool away = (k >= 20 && k < 35) || k >= 95;
    eval.add(with_ball(t, std::make_pair(1u, Eigen::Vector2d(away ? 0.3 : 0.02, 0.0))));
  }
  const EvalReport r = eval.finish();
  const Reacquisition& q = r.reacquisition;
  EXPECT_NEAR(q.first_within_s, 0.05, 1e-9);
  EXPECT_EQ(q.losses, 3u);
  EXPECT_EQ(q.unrecovered, 1u);
  EXPECT_EQ(q.at_placements, 0u);
  ASSERT_EQ(q.all_s.n, 2u);
  EXPECT_NEAR(q.all_s.mean, 0.1, 1e-9);
  EXPECT_NEAR(q.all_s.max, 0.15, 1e-9);
  EXPECT_NEAR(q.all_s.p95, 0.145, 1e-9);
  EXPECT_EQ(q.without_placements_s.n, 2u);
  // The same figures reach the JSON.
  const auto j = nlohmann::json::parse(report_json(r));
  EXPECT_EQ(j["reacquisition"]["losses"], 3);
  EXPECT_NEAR(j["reacquisition"]["all_s"]["max"].get<double>(), 0.15, 1e-9);
}

TEST(TrackingEvalRobots, ASwitchOntoAnotherRobotABreakAndAPhantom) {
  // Yellow 0 stands at (0, 0), yellow 1 at (1, 0); 10 instants 0.1 s apart.
  // The estimate of yellow 0 is right except:
  //   0.3 .. 0.5  at (1.0, 0.02), on yellow 1: one switch, 3 samples
  //   0.7         at (0, 0.2): inaccurate, but on no other robot
  //   0.8         missing while yellow 0 is still there: one break
  // Yellow 1's estimate is always right. A blue 3, not in the truth, is
  // reported at 0.2: one phantom. Samples 9 + 10; robot time 2 x 0.9 s, so
  // one break is 60 / 1.8 per robot-minute.
  GroundTruth truth;
  for (int k = 0; k < 10; ++k)
    for (int id = 0; id < 2; ++id) {
      RobotTruth rt;
      rt.t_s = k * 0.1;
      rt.team = Team::kYellow;
      rt.id = id;
      rt.p_m = Eigen::Vector2d(id, 0.0);
      truth.robots.push_back(rt);
    }
  TrackingEvaluator eval(truth);
  auto robot = [](Team team, int id, Eigen::Vector2d p) {
    RobotEstimate r;
    r.team = team;
    r.id = id;
    r.p_F_m = p;
    return r;
  };
  for (int k = 0; k < 10; ++k) {
    WorldState w;
    w.t_s = k * 0.1;
    Eigen::Vector2d p0(0.0, 0.0);
    if (k >= 3 && k <= 5) p0 = Eigen::Vector2d(1.0, 0.02);
    if (k == 7) p0 = Eigen::Vector2d(0.0, 0.2);
    if (k != 8) w.robots.push_back(robot(Team::kYellow, 0, p0));
    w.robots.push_back(robot(Team::kYellow, 1, Eigen::Vector2d(1.0, 0.0)));
    if (k == 2) w.robots.push_back(robot(Team::kBlue, 3, Eigen::Vector2d(-2.0, 1.0)));
    eval.add(w);
  }
  const EvalReport r = eval.finish();
  const RobotIdentity& id = r.robot_identity;
  EXPECT_EQ(id.samples, 19u);
  EXPECT_EQ(id.switches, 1u);
  EXPECT_EQ(id.samples_on_other, 3u);
  EXPECT_EQ(id.breaks, 1u);
  EXPECT_EQ(id.phantom_samples, 1u);
  EXPECT_NEAR(id.robot_s, 1.8, 1e-9);
  EXPECT_NEAR(id.breaks_per_robot_minute(), 60.0 / 1.8, 1e-6);
  EXPECT_EQ(r.robot_samples_missing, 1u);
}

TEST(TrackingEvalRobots, ReappearingOnAnotherRobotIsASwitch) {
  // Yellow 0's estimate vanishes at 0.1 (a break) and comes back at 0.2 on
  // yellow 1 (a restarted track with the wrong robot: a switch).
  GroundTruth truth;
  for (int k = 0; k < 3; ++k)
    for (int id = 0; id < 2; ++id) {
      RobotTruth rt;
      rt.t_s = k * 0.1;
      rt.id = id;
      rt.p_m = Eigen::Vector2d(id, 0.0);
      truth.robots.push_back(rt);
    }
  TrackingEvaluator eval(truth);
  for (int k = 0; k < 3; ++k) {
    WorldState w;
    w.t_s = k * 0.1;
    if (k != 1) {
      RobotEstimate r;
      r.id = 0;
      r.p_F_m = Eigen::Vector2d(k == 0 ? 0.0 : 1.0, 0.0);
      w.robots.push_back(r);
    }
    eval.add(w);
  }
  const EvalReport r = eval.finish();
  EXPECT_EQ(r.robot_identity.breaks, 1u);
  EXPECT_EQ(r.robot_identity.switches, 1u);
  EXPECT_EQ(r.robot_identity.samples_on_other, 1u);
}

TEST(TrackingEvalRobots, ATrueRobotCountsOnceWhenTwoTruthRowsFallInOneInstant) {
  // Two capture times 0.4 ms apart (closer than the 1 ms tolerance) both
  // hold yellow 0, at x = 0 and x = 0.01. Evaluated at t = 0.0003 the row
  // at 0.0004 is the nearer one: one sample, and the estimate at x = 0.004
  // is 6 mm from that row.
  GroundTruth truth;
  for (double t : {0.0, 0.0004}) {
    RobotTruth rt;
    rt.t_s = t;
    rt.p_m = Eigen::Vector2d(t == 0.0 ? 0.0 : 0.01, 0.0);
    truth.robots.push_back(rt);
  }
  TrackingEvaluator eval(truth);
  WorldState w;
  w.t_s = 0.0003;
  RobotEstimate r;
  r.p_F_m = Eigen::Vector2d(0.004, 0.0);
  w.robots.push_back(r);
  eval.add(w);
  const EvalReport rep = eval.finish();
  EXPECT_EQ(rep.robot_identity.samples, 1u);
  ASSERT_EQ(rep.robot_position_m.n, 1u);
  EXPECT_NEAR(rep.robot_position_m.max, 0.006, 1e-12);
}

}  // namespace
}  // namespace vigil
