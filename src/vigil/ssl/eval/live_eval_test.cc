// The live scorer on made-up runs whose answers are known: the truth
// interpolated between rows (and not across a placement), timestamps that
// go back counted, a tracker stamping with the exact clock scored at zero
// clock error, and a kick that shows in the third frame after its sighting.
#include "vigil/ssl/eval/live_eval.h"

#include <gtest/gtest.h>

namespace vigil {
namespace {

/// A ball rolling along x at 1 m/s, a row every 1/60 s from t = 0; at
/// kick_at it is kicked to 4 m/s along y.
GroundTruth rolling(double seconds, double kick_at = 1e9) {
  GroundTruth t;
  Eigen::Vector3d p(0, 0, 0.0215), v(1, 0, 0);
  for (int i = 0; i * (1.0 / 60) <= seconds; ++i) {
    const double ts = i / 60.0;
    if (ts >= kick_at && v.y() == 0) v = Eigen::Vector3d(0, 4, 0);
    t.balls.push_back({static_cast<std::uint32_t>(i), ts, p, v});
    p += v / 60.0;
  }
  return t;
}

PublishedFrame frame(double receive_s, double t_s, Eigen::Vector3d p, Eigen::Vector3d v = Eigen::Vector3d::Zero()) {
  return {receive_s, t_s, true, p, v};
}

TEST(LiveEval, TheTruthIsInterpolatedBetweenRowsButNotAcrossAPlacement) {
  GroundTruth t = rolling(1.0);
  const auto mid = truth_ball_at(t, 0.5 / 60.0);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->p_m.x(), 0.5 / 60.0, 1e-12);
  EXPECT_FALSE(truth_ball_at(t, -0.01)) << "before the first row";
  EXPECT_FALSE(truth_ball_at(t, 2.0)) << "after the last";
  t.balls[30].p_m.x() += 1.0;  // put down elsewhere
  EXPECT_FALSE(truth_ball_at(t, 29.5 / 60.0));
  EXPECT_TRUE(truth_ball_at(t, 28.5 / 60.0));
}

TEST(LiveEval, AnExactTrackerOnAnExactClockScoresZero) {
  const GroundTruth truth = rolling(3.0);
  // Vision's clock runs 2 % slow and starts at 100 s; packets take 2 ms.
  auto capture_at = [](double wall) { return 100.0 + 0.98 * wall; };
  std::vector<SentPacket> sent;
  for (double w = 0; w < 3.0; w += 1.0 / 60) sent.push_back({w + 0.002, capture_at(w) - 100.0});
  std::vector<PublishedFrame> frames;
  for (double w = 0.01; w < 3.0; w += 0.01) {
    const double t = capture_at(w - 0.002) - 100.0;  // what the oracle makes of receipt at w
    const auto bt = truth_ball_at(truth, t);
    if (bt) frames.push_back(frame(w, t, bt->p_m, bt->v_m_s));
  }
  const LiveEvalReport r = score_live(truth, sent, frames);
  EXPECT_EQ(r.timestamps_not_increasing, 0u);
  EXPECT_LT(r.ball_m.max, 1e-9);
  EXPECT_NEAR(r.oracle_drift, 0.02, 1e-6);
  EXPECT_LT(r.clock_error_s.max, 1e-6);
  EXPECT_GT(r.horizon_s.median, 0.0);
  EXPECT_LT(r.horizon_s.max, 1.0 / 60 + 0.001) << "never more than a frame past the newest packet";
  EXPECT_EQ(r.kicks.kicks, 0u);
}

TEST(LiveEval, TimestampsThatDoNotIncreaseAreCounted) {
  const GroundTruth truth = rolling(1.0);
  std::vector<PublishedFrame> frames = {frame(0.1, 0.10, {0.1, 0, 0}), frame(0.11, 0.11, {0.11, 0, 0}),
                                        frame(0.12, 0.09, {0.09, 0, 0}), frame(0.13, 0.09, {0.09, 0, 0}),
                                        frame(0.14, 0.14, {0.14, 0, 0})};
  const LiveEvalReport r = score_live(truth, {}, frames);
  EXPECT_EQ(r.timestamps_not_increasing, 2u);
  EXPECT_NEAR(r.largest_step_back_s, 0.02, 1e-12);
  EXPECT_EQ(r.frames_scored, 5u);
}

TEST(LiveEval, AKickIsShownWhenTheBallGoesTheNewWayAtTheNewSpeed) {
  const double kick_at = 1.0;
  const GroundTruth truth = rolling(2.0, kick_at);
  std::vector<SentPacket> sent;
  for (int i = 0; i <= 120; ++i) sent.push_back({i / 60.0 + 0.001, i / 60.0});
  // Frames every 10 ms stamped at receipt; the first two after the kick's
  // first sighting still go the old way, the third goes the new way.
  std::vector<PublishedFrame> frames;
  const double sighting_send = sent[60].send_s;
  int after = 0;
  for (double w = 0.005; w < 2.0; w += 0.01) {
    const auto bt = truth_ball_at(truth, w);
    if (!bt) continue;
    Eigen::Vector3d v = bt->v_m_s;
    if (w > sighting_send && after++ < 2) v = Eigen::Vector3d(1, 0, 0);
    if (w < sighting_send && w >= kick_at) v = Eigen::Vector3d(1, 0, 0);  // not yet seen
    frames.push_back(frame(w, w, bt->p_m, v));
  }
  const LiveEvalReport r = score_live(truth, sent, frames);
  ASSERT_EQ(r.kicks.kicks, 1u);
  EXPECT_EQ(r.kicks.never_shown, 0u);
  EXPECT_EQ(r.kicks.frames.max, 2.0) << "the third frame after the sighting";
  EXPECT_NEAR(r.kicks.s.max, 0.025 - 0.001 + 0.005, 0.006);
  EXPECT_GE(r.frames_before_sighting, 1u) << "stamped after the kick, received before its sighting was sent";
}

}  // namespace
}  // namespace vigil
