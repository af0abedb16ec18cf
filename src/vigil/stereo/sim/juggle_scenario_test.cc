// The juggling world is the sensor's test bench: its truth must be Newton's
// (or its deviations documented), its impacts must be where the velocity
// jumps, and the named scenarios must really contain what they promise (balls
// out of view for the paper's 0.25-0.5 s, images that cross in one camera).
// Expected values are derived here from the trajectories and the cameras,
// not read back from the builder's plan.
#include "vigil/stereo/sim/juggle_scenario.h"

#include "vigil/stereo/sim/juggle_rig.h"
#include "vigil/core/units.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vigil::sim {
namespace {

JuggleScenario scenario(const std::string& name, std::uint64_t seed = 1, double duration_s = 20.0, double drag = 0.0,
                        int balls = 0) {
  JuggleOptions o;
  o.name = name;
  o.seed = seed;
  o.duration_s = duration_s;
  o.drag_per_m = drag;
  o.balls = balls;
  return make_juggle_scenario(o, make_juggle_rig());
}

// Times (1 ms apart) at which a ball's velocity jumps by more than 0.5 m/s:
// derived from the truth alone.
std::vector<double> velocity_jumps(const JuggleScenario& s, int ball, double t0, double t1) {
  std::vector<double> jumps;
  const double h = 1e-3;
  Eigen::Vector3d v_prev = s.state(ball, t0).v_WB;
  for (double t = t0 + h; t <= t1; t += h) {
    const Eigen::Vector3d v = s.state(ball, t).v_WB;
    if ((v - v_prev).norm() > 0.5) jumps.push_back(t);
    v_prev = v;
  }
  return jumps;
}

TEST(JuggleRig, IsTheSpecifiedStereoPair) {
  const CameraRig rig = make_juggle_rig();
  ASSERT_EQ(rig.size(), 2);
  const Eigen::Vector3d target(0.0, 0.0, 0.9);
  for (const PinholeCamera& c : rig.cameras()) {
    EXPECT_EQ(c.width_px, 1280);
    EXPECT_EQ(c.height_px, 1024);
    EXPECT_GT(c.focal_px(), 1000.0);
    EXPECT_LT(c.focal_px(), 1200.0);
    const double distance = (c.centre_world() - target).norm();
    EXPECT_GT(distance, 2.0);
    EXPECT_LT(distance, 3.0);
    // The target is on the optical axis: it projects onto the principal point.
    const auto px = c.project(target);
    ASSERT_TRUE(px);
    EXPECT_NEAR(px->x(), c.K(0, 2), 1e-6);
    EXPECT_NEAR(px->y(), c.K(1, 2), 1e-6);
    // Mild barrel distortion: a corner pixel's ray is 2-8 % further out
    // than the undistorted pinhole would put it.
    const Eigen::Vector2d corner(-0.5, -0.5);
    const Eigen::Vector2d pinhole((corner.x() - c.K(0, 2)) / c.K(0, 0), (corner.y() - c.K(1, 2)) / c.K(1, 1));
    const double ratio = c.undistort(corner).norm() / pinhole.norm();
    EXPECT_GT(ratio, 1.02) << c.name;
    EXPECT_LT(ratio, 1.08) << c.name;
  }
  EXPECT_NEAR((rig.camera(0).centre_world() - rig.camera(1).centre_world()).norm(), 1.0, 1e-12);
}

TEST(JuggleScenario, BallisticTruthObeysGravityBetweenImpacts) {
  for (const char* name : {"one", "two", "high", "cross", "five"}) {
    const JuggleScenario s = scenario(name, 3, 8.0);
    const double h = 1e-3;
    int checked = 0;
    for (int b = 0; b < s.balls(); ++b) {
      for (double t = 0.0; t < s.duration_s(); t += 0.0037) {
        const BallState c = s.state(b, t), before = s.state(b, t - h), after = s.state(b, t + h);
        if (!(c.in_flight && before.in_flight && after.in_flight)) continue;
        const Eigen::Vector3d a = (after.p_WB - 2.0 * c.p_WB + before.p_WB) / (h * h);
        const Eigen::Vector3d v = (after.p_WB - before.p_WB) / (2.0 * h);
        // Skip the few samples whose +-1 ms straddles an impact or a catch.
        if ((after.v_WB - before.v_WB - 2.0 * h * Eigen::Vector3d(0, 0, -kGravity_m_s2)).norm() > 1e-6) continue;
        EXPECT_NEAR(a.x(), 0.0, 1e-4) << name << " ball " << b << " t " << t;
        EXPECT_NEAR(a.y(), 0.0, 1e-4) << name << " ball " << b << " t " << t;
        EXPECT_NEAR(a.z(), -kGravity_m_s2, 1e-4) << name << " ball " << b << " t " << t;
        EXPECT_NEAR((v - c.v_WB).norm(), 0.0, 1e-6) << "velocity is the derivative of position";
        ++checked;
      }
    }
    EXPECT_GT(checked, 500) << name;
  }
}

TEST(JuggleScenario, ImpactTimesMatchVelocityJumps) {
  for (const char* name : {"one", "two", "high", "cross"}) {
    const JuggleScenario s = scenario(name, 5, 10.0);
    std::vector<double> listed;
    for (const PaddleImpact& im : s.impacts()) {
      if (im.t_s < 0.5 || im.t_s > 9.5) continue;
      listed.push_back(im.t_s);
      const BallState before = s.state(im.ball, im.t_s - 1e-9), after = s.state(im.ball, im.t_s);
      EXPECT_NEAR((before.p_WB - after.p_WB).norm(), 0.0, 1e-6) << "the ball does not jump, only its velocity";
      EXPECT_NEAR((before.v_WB - im.v_WB_before).norm(), 0.0, 1e-6);
      EXPECT_NEAR((after.v_WB - im.v_WB_after).norm(), 0.0, 1e-9);
      EXPECT_LT(before.v_WB.z(), -2.0) << "falls onto the paddle";
      EXPECT_GT(after.v_WB.z(), 2.0) << "leaves it upwards";
      // The recorded paddle state reproduces the jump through the impact model.
      const Eigen::Vector3d n = im.v_WP.normalized();
      const Eigen::Vector3d v_model = im.v_WB_before - (1.0 + im.restitution) * (im.v_WB_before - im.v_WP).dot(n) * n;
      EXPECT_NEAR((v_model - im.v_WB_after).norm(), 0.0, 1e-9) << name << " impact at " << im.t_s;
      EXPECT_NEAR((im.p_WP + s.ball_radius_m() * n - im.p_WB).norm(), 0.0, 1e-12) << "contact under the ball";
    }
    std::vector<double> found;
    for (int b = 0; b < s.balls(); ++b)
      for (double t : velocity_jumps(s, b, 0.5, 9.5)) found.push_back(t);
    std::sort(found.begin(), found.end());
    ASSERT_EQ(found.size(), listed.size()) << name;
    for (std::size_t i = 0; i < found.size(); ++i)
      EXPECT_NEAR(found[i], listed[i], 1.0e-3 + 1e-9) << name << ": jump " << i;
    // One paddle: impacts of different balls are apart in time.
    for (std::size_t i = 1; i < listed.size(); ++i) EXPECT_GT(listed[i] - listed[i - 1], 0.2) << name;
  }
}

// Out-of-view intervals of every ball in every camera, from projecting the
// truth at 1 ms: [start, end) of each time the centre is outside the image.
struct Interval {
  double t0, t1;
};
std::vector<Interval> out_of_view(const JuggleScenario& s, const PinholeCamera& c, int ball, double t0, double t1) {
  std::vector<Interval> out;
  bool was_out = false;
  double start = 0.0;
  for (double t = t0; t <= t1; t += 1e-3) {
    const auto px = c.project(s.state(ball, t).p_WB);
    const bool is_out = !px || !c.in_image(*px);
    if (is_out && !was_out) start = t;
    if (!is_out && was_out && start > t0) out.push_back({start, t});
    was_out = is_out;
  }
  return out;
}

TEST(JuggleScenario, HighJugglesLeaveTheViewForAQuarterToHalfASecond) {
  const CameraRig rig = make_juggle_rig();
  for (int balls : {1, 2}) {
    const JuggleScenario s = scenario("high", 11, 12.0, 0.0, balls);
    for (int c = 0; c < rig.size(); ++c) {
      for (int b = 0; b < s.balls(); ++b) {
        const auto gone = out_of_view(s, rig.camera(c), b, 0.0, 12.0);
        // Each flight lasts about 1.2 s: about ten flights, each leaving.
        EXPECT_GE(gone.size(), 8u) << "camera " << c << " ball " << b;
        for (const Interval& g : gone) {
          EXPECT_GE(g.t1 - g.t0, 0.25) << "camera " << c << " ball " << b << " at " << g.t0;
          EXPECT_LE(g.t1 - g.t0, 0.5) << "camera " << c << " ball " << b << " at " << g.t0;
          // It leaves at the top: the ball is near its apex.
          const BallState mid = s.state(b, 0.5 * (g.t0 + g.t1));
          EXPECT_TRUE(mid.in_flight);
          EXPECT_NEAR(mid.v_WB.z(), 0.0, 1.5);
        }
      }
    }
  }
  // The ordinary two-juggle stays in view.
  const JuggleScenario two = scenario("two", 11, 12.0);
  for (int b = 0; b < two.balls(); ++b) EXPECT_TRUE(out_of_view(two, rig.camera(0), b, 0.0, 12.0).empty());
}

TEST(JuggleScenario, CrossImagesCrossInCameraZeroButNotInCameraOne) {
  const CameraRig rig = make_juggle_rig();
  const JuggleScenario s = scenario("cross", 2, 10.0);
  const PinholeCamera &c0 = rig.camera(0), &c1 = rig.camera(1);
  auto image_gap = [&](const PinholeCamera& c, double t) {
    return (*c.project(s.state(0, t).p_WB) - *c.project(s.state(1, t).p_WB)).norm();
  };
  // Local minima of the image distance in camera 0, in 0.45 s windows: A's
  // second half-flight meets B's first once per 0.9 s round.
  int crossings = 0;
  for (double w0 = 0.5; w0 + 0.45 < 9.5; w0 += 0.45) {
    double best = 1e9, t_best = 0.0;
    for (double t = w0; t < w0 + 0.45; t += 5e-4) {
      const double g = image_gap(c0, t);
      if (g < best) best = g, t_best = t;
    }
    if (best > 20.0) continue;
    ++crossings;
    // A ball's image is ~34 px across: centres within a few px is a crossing.
    EXPECT_LT(best, 4.0) << "near miss at " << t_best;
    EXPECT_GT(image_gap(c1, t_best), 50.0) << "camera 1 sees them apart at " << t_best;
    // ...because they are really 0.3-0.5 m apart, one behind the other.
    const double depth_gap = (s.state(0, t_best).p_WB - s.state(1, t_best).p_WB).norm();
    EXPECT_GT(depth_gap, 0.3);
    EXPECT_LT(depth_gap, 0.5);
  }
  EXPECT_GE(crossings, 9) << "one crossing per 0.9 s round";
}

TEST(JuggleScenario, FiveBallCascadeIsThrownAndCaughtByTwoHands) {
  const JuggleScenario s = scenario("five", 4, 10.0);
  ASSERT_EQ(s.balls(), 5);
  EXPECT_TRUE(s.impacts().empty());
  int throws = 0, catches = 0;
  for (const HandEvent& e : s.hand_events()) {
    if (e.t_s < 0.0 || e.t_s > 10.0) continue;
    (e.kind == HandEventKind::kThrow ? throws : catches)++;
    // Throws from the inner, catches at the outer side of the hand.
    if (e.kind == HandEventKind::kThrow) {
      EXPECT_LT(std::abs(e.p_WB.x()), 0.15);
      EXPECT_GT(e.v_WB.z(), 3.0);
      EXPECT_EQ(e.hand, e.p_WB.x() > 0 ? 0 : 1);
    } else {
      EXPECT_GT(std::abs(e.p_WB.x()), 0.25);
      EXPECT_LT(e.v_WB.z(), -3.0);
    }
  }
  // A throw every 0.22 s.
  EXPECT_NEAR(throws, 10.0 / 0.22, 2.0);
  EXPECT_NEAR(catches, throws, 2);
  // Each ball is in flight for 0.84 of every 1.1 s, and held in between on
  // a path that is not ballistic.
  for (int b = 0; b < 5; ++b) {
    int flying = 0, held = 0, non_ballistic = 0;
    for (double t = 0.0; t < 10.0; t += 1e-3) {
      const BallState st = s.state(b, t);
      if (st.in_flight) {
        ++flying;
      } else {
        ++held;
        if ((st.a_WB - Eigen::Vector3d(0, 0, -kGravity_m_s2)).norm() > 1.0) ++non_ballistic;
      }
    }
    EXPECT_NEAR(flying / 10000.0, 0.84 / 1.1, 0.03) << "ball " << b;
    EXPECT_GT(non_ballistic, held / 2) << "ball " << b;
  }
  // No two balls pass through each other.
  double closest = 1e9;
  for (double t = 0.0; t < 10.0; t += 2e-3)
    for (int a = 0; a < 5; ++a)
      for (int b = a + 1; b < 5; ++b) closest = std::min(closest, (s.state(a, t).p_WB - s.state(b, t).p_WB).norm());
  EXPECT_GT(closest, 2.0 * s.ball_radius_m());
}

TEST(JuggleScenario, DragBendsFlightsButImpactsStayWherePlanned) {
  const double k = 0.05;
  const JuggleScenario s = scenario("two", 6, 6.0, k);
  const double h = 1e-3;
  int checked = 0;
  for (double t = 0.3; t < 5.7; t += 0.0113) {
    for (int b = 0; b < 2; ++b) {
      const BallState c = s.state(b, t), before = s.state(b, t - h), after = s.state(b, t + h);
      if (!(c.in_flight && before.in_flight && after.in_flight) || (after.v_WB - before.v_WB).norm() > 0.1) continue;
      const Eigen::Vector3d a = (after.p_WB - 2.0 * c.p_WB + before.p_WB) / (h * h);
      const Eigen::Vector3d expected = Eigen::Vector3d(0, 0, -kGravity_m_s2) - k * c.v_WB.norm() * c.v_WB;
      EXPECT_NEAR((a - expected).norm(), 0.0, 2e-3) << "t " << t;
      ++checked;
    }
  }
  EXPECT_GT(checked, 400);
  // A flight still lands exactly on the next impact point.
  for (const PaddleImpact& im : s.impacts()) {
    const BallState before = s.state(im.ball, im.t_s - 1e-9);
    EXPECT_NEAR((before.p_WB - im.p_WB).norm(), 0.0, 1e-6);
  }
}

TEST(JuggleScenario, TheSameSeedGivesTheSameWorld) {
  const JuggleScenario a = scenario("two", 9, 5.0), b = scenario("two", 9, 5.0), c = scenario("two", 10, 5.0);
  double same = 0.0, differ = 0.0;
  for (double t = 0.0; t < 5.0; t += 0.01) {
    same = std::max(same, (a.state(1, t).p_WB - b.state(1, t).p_WB).norm());
    differ = std::max(differ, (a.state(1, t).p_WB - c.state(1, t).p_WB).norm());
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(differ, 0.01);
}

TEST(JuggleScenario, BadOptionsAreRefusedWithTheReason) {
  JuggleOptions o;
  o.name = "seven";
  EXPECT_THROW(
      {
        try {
          make_juggle_scenario(o, make_juggle_rig());
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("unknown scenario 'seven'"), std::string::npos) << e.what();
          throw;
        }
      },
      std::invalid_argument);
  o.name = "five";
  o.balls = 4;
  EXPECT_THROW(make_juggle_scenario(o, make_juggle_rig()), std::invalid_argument);
  // A camera that sees everything: high juggles cannot leave it.
  JuggleRigOptions wide;
  wide.focal_scale = 0.15;
  wide.distortion_scale = 0.0;
  o.name = "high";
  o.balls = 0;
  EXPECT_THROW(make_juggle_scenario(o, make_juggle_rig(wide)), std::invalid_argument);
}

TEST(JuggleScenario, SegmentsMustBeContiguous) {
  TrajectorySegment a;
  a.kind = SegmentKind::kLost;
  a.t0_s = 0.0;
  a.t1_s = 1.0;
  TrajectorySegment b = a;
  b.t0_s = 1.5;
  b.t1_s = 2.0;
  EXPECT_THROW(JuggleScenario("x", 1.0, 0.03, {{a, b}}, {}, {}), std::invalid_argument);
  b.t0_s = 1.0;
  const JuggleScenario ok("x", 1.0, 0.03, {{a, b}}, {}, {});
  EXPECT_FALSE(ok.state(0, 0.5).present);
}

}  // namespace
}  // namespace vigil::sim
