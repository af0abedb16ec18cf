#include "vigil/ssl/sources/tracked/tracked_frame_decoder.h"

#include "vigil/ssl/sinks/tracked_frame_encoder.h"

#include <gtest/gtest.h>

#include <limits>

namespace vigil {
namespace {

WorldState a_world() {
  WorldState w;
  w.t_s = 1700000000.25;
  BallEstimate b;
  b.p_F_m = {1.25, -0.5, 0.3};
  b.v_F_m_s = {2.0, 1.0, -0.5};
  b.visibility = 0.75;
  w.balls.push_back(b);
  RobotEstimate r;
  r.team = Team::kBlue;
  r.id = 7;
  r.p_F_m = {-2.0, 1.5};
  r.orientation_rad = 1.0;
  r.v_F_m_s = {0.5, -0.25};
  r.omega_rad_s = 2.0;
  r.visibility = 1.0;
  w.robots.push_back(r);
  KickEvent k;
  k.p_F_m = {0.5, 0.5};
  k.v_F_m_s = {3.0, 0.0};
  k.vz_m_s = 2.0;
  k.chip = true;
  k.t_start_s = 1700000000.0;
  k.t_stop_s = 1700000002.0;
  k.p_stop_F_m = {4.0, 0.5};
  w.kick = k;
  return w;
}

TEST(TrackedFrameDecoder, ReadsBackWhatTheEncoderWrites) {
  vigil::tracked::TrackerWrapperPacket p;
  encode_tracked_frame(a_world(), 42, {"u-1", "vigil"}, p);
  DecodedTrackedFrame d;
  TrackedFrameCounters c;
  ASSERT_TRUE(decode_tracked_frame(p.SerializeAsString(), d, c));
  EXPECT_EQ(d.uuid, "u-1");
  EXPECT_EQ(d.source_name, "vigil");
  EXPECT_EQ(d.frame_number, 42u);
  const WorldState& w = d.world;
  EXPECT_DOUBLE_EQ(w.t_s, 1700000000.25);
  ASSERT_EQ(w.balls.size(), 1u);
  EXPECT_NEAR((w.balls[0].p_F_m - Eigen::Vector3d(1.25, -0.5, 0.3)).norm(), 0.0, 1e-6);  // floats on the wire
  EXPECT_NEAR((w.balls[0].v_F_m_s - Eigen::Vector3d(2.0, 1.0, -0.5)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(w.balls[0].visibility, 0.75, 1e-6);
  ASSERT_EQ(w.robots.size(), 1u);
  EXPECT_EQ(w.robots[0].team, Team::kBlue);
  EXPECT_EQ(w.robots[0].id, 7);
  EXPECT_NEAR(w.robots[0].orientation_rad, 1.0, 1e-6);
  EXPECT_NEAR(w.robots[0].omega_rad_s, 2.0, 1e-6);
  ASSERT_TRUE(w.kick.has_value());
  EXPECT_TRUE(w.kick->chip);
  EXPECT_NEAR(w.kick->p_stop_F_m.x(), 4.0, 1e-6);
  EXPECT_EQ(c.packets, 1u);
  EXPECT_EQ(c.undecodable + c.dropped, 0u);
}

TEST(TrackedFrameDecoder, BadPacketsAndBadNumbersAreCountedAndTheRestKept) {
  DecodedTrackedFrame d;
  TrackedFrameCounters c;
  EXPECT_FALSE(decode_tracked_frame("not a packet at all", d, c));
  vigil::tracked::TrackerWrapperPacket empty;
  empty.set_uuid("u");
  EXPECT_FALSE(decode_tracked_frame(empty.SerializeAsString(), d, c)) << "no tracked frame in it";
  EXPECT_EQ(c.undecodable, 2u);

  WorldState w = a_world();
  BallEstimate nan_ball = w.balls[0];
  nan_ball.p_F_m.x() = std::numeric_limits<double>::quiet_NaN();
  w.balls.push_back(nan_ball);
  vigil::tracked::TrackerWrapperPacket p;
  encode_tracked_frame(w, 1, {"u", "other"}, p);
  p.mutable_tracked_frame()->mutable_robots(0)->mutable_robot_id()->clear_team();
  ASSERT_TRUE(decode_tracked_frame(p.SerializeAsString(), d, c));
  EXPECT_EQ(d.world.balls.size(), 1u) << "the NaN ball dropped, the good one kept";
  EXPECT_TRUE(d.world.robots.empty()) << "a robot without a team dropped";
  EXPECT_EQ(c.dropped, 2u);
}

}  // namespace
}  // namespace vigil
