// End-to-end tests of the SSL tracker on simulated worlds: the properties a
// user relies on (late frames folded in exactly, duplicates ignored, bad
// detections counted, false balls never taking over a seen ball).
#include "vigil/ssl/world/tracker.h"

#include "vigil/ssl/eval/tracking_eval.h"
#include "vigil/ssl/sim/ssl_scenario.h"

#include <gtest/gtest.h>

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace vigil {
namespace {

struct TrackRun {
  EvalReport report;
  TrackerCounters counters;
  WorldState final_state;
};

// Feeds packets in the given order; scores one output per packet.
TrackRun track(const sim::SimOutput& s, const std::vector<sim::SimPacket>& packets, TrackerOptions o = {}) {
  Tracker tracker(o);
  tracker.set_geometry(s.geometry);
  TrackingEvaluator eval(s.truth);
  for (const sim::SimPacket& p : packets) {
    tracker.add_frame(p.frame);
    if (!tracker.has_pending()) eval.add(tracker.state_at(p.frame.t_capture_s));
  }
  tracker.flush();
  TrackRun r;
  r.report = eval.finish();
  r.counters = tracker.counters();
  r.final_state = tracker.state_at(tracker.time());
  return r;
}

TEST(Tracker, TracksTheBallOfACleanScenarioBetterThanRawVision) {
  const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 3, 30.0));
  const TrackRun r = track(s, s.packets);
  // Raw detections carry 3 mm of noise per axis (median ~3.5 mm).
  EXPECT_LT(r.report.ball_position_physical_m.median, 0.0030);
  EXPECT_GT(r.report.within_share(), 0.99);
  EXPECT_LT(r.report.robot_position_m.rmse, 0.0045);
  EXPECT_EQ(r.report.takeovers, r.report.placements) << "only placements may move the ball far";
}

// The simulator's chips scenario (seed 7, 20 s: chip kicks seen, as by
// SSL-Vision, at their ground projections through calibrated cameras) and
// the tracker's run on it with the default options, which the chip tests
// compare an option against.
struct ChipsScenarioRun {
  sim::SimOutput sim;
  TrackRun defaults;
};
const ChipsScenarioRun& chips_scenario_run() {
  static const ChipsScenarioRun r = [] {
    ChipsScenarioRun c;
    c.sim = sim::run_scenario(sim::scenario("chips", 7, 20.0));
    c.defaults = track(c.sim, c.sim.packets);
    return c;
  }();
  return r;
}

// The chip detector and filter follow the ball in 3D, which the rolling
// filter alone cannot.
TEST(Tracker, ChipKicksAreFollowedInTheAirFromGroundProjections) {
  const sim::SimOutput& s = chips_scenario_run().sim;
  TrackerOptions off;
  off.chips.enabled = false;
  const TrackRun& with = chips_scenario_run().defaults;
  const TrackRun without = track(s, s.packets, off);
  EXPECT_GT(with.counters.chips_detected, 2u);
  EXPECT_EQ(without.counters.chips_detected, 0u);
  EXPECT_LT(with.report.ball_position_physical_m.rmse, 0.5 * without.report.ball_position_physical_m.rmse);
  EXPECT_GT(with.report.within_share(), without.report.within_share() + 0.03);
  EXPECT_GT(with.report.within_share(), 0.95);

  // The kick the tracker publishes says "chip": a launch velocity upwards.
  Tracker tracker;
  tracker.set_geometry(s.geometry);
  int chip_kicks = 0;
  for (const sim::SimPacket& p : s.packets) {
    tracker.add_frame(p.frame);
    const WorldState w = tracker.state_at(p.frame.t_capture_s);
    if (w.kick && w.kick->chip) {
      ++chip_kicks;
      EXPECT_GT(w.kick->vz_m_s, 0.5);
      EXPECT_GT(w.kick->t_stop_s, w.kick->t_start_s);
    }
  }
  EXPECT_GT(chip_kicks, 0);
}

// Until the chip test decides, the kicked ball's output is the mixture of
// the rolling estimate and the parabola (options chips.soft_decision): on
// the simulated chips the error is smaller with it (measured: 11.6 against
// 22.1 mm RMSE over these 20 s), and the same chips are recognised.
TEST(Tracker, TheSoftChipDecisionLowersTheErrorBeforeAChipIsRecognised) {
  const sim::SimOutput& s = chips_scenario_run().sim;
  TrackerOptions hard;
  hard.chips.soft_decision = false;
  const TrackRun& soft = chips_scenario_run().defaults;
  const TrackRun without = track(s, s.packets, hard);
  std::printf("[soft chip decision] ball RMSE %.2f mm, without %.2f mm\n",
              soft.report.ball_position_physical_m.rmse * 1e3, without.report.ball_position_physical_m.rmse * 1e3);
  EXPECT_LT(soft.report.ball_position_physical_m.rmse, 0.95 * without.report.ball_position_physical_m.rmse);
  EXPECT_EQ(soft.counters.chips_detected, without.counters.chips_detected);
}

// A flight whose ball is still seen beside it but no longer inside its
// gate is set right from its hop's own sightings (chips.refit) instead of
// being given up in the air. In the simulated chips at seed 7 the hop after
// the chip at 25.08 s leaves its bounce at 1.8 m/s up where the damping in
// use says 1.5: the flight had drifted 70 mm low by 25.88 s and was lost
// there, 0.2 s before the ball came down (`vigil eval --scenario chips
// --seed 7 --duration 30`: 20.48 mm RMSE without, 17.18 with; this test's
// run prints 19.91 and 16.33). At seed 13 the two flights lost are balls hit in the air:
// their hops' sightings fit no parabola, and they are still given up.
TEST(Tracker, AFlightThatDriftsOffItsBallIsSetRightNotLost) {
  const sim::SimOutput s7 = sim::run_scenario(sim::scenario("chips", 7, 30.0));
  TrackerOptions no_refit;
  no_refit.chips.refit.enabled = false;
  const TrackRun with = track(s7, s7.packets), without = track(s7, s7.packets, no_refit);
  std::printf("[refit] seed 7: %.2f mm, without %.2f mm; refitted %llu, lost in the air %llu (without: %llu)\n",
              with.report.ball_position_physical_m.rmse * 1e3, without.report.ball_position_physical_m.rmse * 1e3,
              static_cast<unsigned long long>(with.counters.flights_refitted),
              static_cast<unsigned long long>(with.counters.chip_flights_aborted),
              static_cast<unsigned long long>(without.counters.chip_flights_aborted));
  EXPECT_GE(with.counters.flights_refitted, 1u);
  EXPECT_EQ(without.counters.flights_refitted, 0u);
  EXPECT_LT(with.counters.chip_flights_aborted, without.counters.chip_flights_aborted);
  EXPECT_LT(with.report.ball_position_physical_m.rmse, 0.9 * without.report.ball_position_physical_m.rmse);

  const sim::SimOutput s13 = sim::run_scenario(sim::scenario("chips", 13, 30.0));
  const TrackRun hit = track(s13, s13.packets), hit_without = track(s13, s13.packets, no_refit);
  EXPECT_EQ(hit.counters.flights_refitted, 0u);
  EXPECT_EQ(hit.counters.chip_flights_aborted, hit_without.counters.chip_flights_aborted);
  EXPECT_GE(hit.counters.chip_flights_aborted, 1u);
}

TEST(Tracker, ReportedHeightsAreFollowedInTheAir) {
  // A source that reports heights (grSim without projection): each flight
  // starts from its first sighting off the floor and the chip filter
  // follows it, bounces included, instead of the rolling filter smoothing
  // a ball that flies without friction.
  sim::ScenarioOptions so = sim::scenario("chips", 7, 20.0);
  so.report_ball_height = true;
  const sim::SimOutput s = sim::run_scenario(so);
  TrackerOptions off;
  off.chips.enabled = false;
  const TrackRun with = track(s, s.packets);
  const TrackRun without = track(s, s.packets, off);
  EXPECT_GT(with.counters.flights_from_heights, 2u);
  EXPECT_EQ(with.counters.chips_detected, 0u);  // nothing to detect: the heights are measured
  // Measured 2.84 against 3.02 mm: the scenario's chips are a small share
  // of its 20 s.
  EXPECT_LT(with.report.ball_position_physical_m.rmse, 0.97 * without.report.ball_position_physical_m.rmse)
      << with.report.ball_position_physical_m.rmse << " vs " << without.report.ball_position_physical_m.rmse;
  EXPECT_GE(with.report.within_share(), without.report.within_share());

  // The published height is the measured flight's, to a few millimetres.
  Tracker tracker;
  tracker.set_geometry(s.geometry);
  double sum2 = 0.0;
  int airborne = 0;
  for (const sim::SimPacket& p : s.packets) {
    tracker.add_frame(p.frame);
    const long row = s.truth.ball_at(p.frame.t_capture_s);
    if (row < 0 || s.truth.balls[row].p_m.z() < 0.1) continue;
    const WorldState w = tracker.state_at(p.frame.t_capture_s);
    ASSERT_FALSE(w.balls.empty());
    const double dz = w.balls.front().p_F_m.z() - s.truth.balls[row].p_m.z();
    sum2 += dz * dz;
    ++airborne;
  }
  ASSERT_GT(airborne, 30);
  EXPECT_LT(std::sqrt(sum2 / airborne), 0.01) << "over " << airborne << " airborne packets";
}

// Walls as grSim's: they stand 0.4 m further out than the geometry says,
// and a ball rolling into one comes back at half its speed, hopping off it
// in the air. Seen from one camera the hop's ground projection runs towards
// the camera, away from the ball; the wall model (ssl/world/ball_wall_contact.h)
// finds where a wall stands from the first bounce off it, and from then on
// follows the hops off it. Scored: the frames of the hops off walls that a
// ball had bounced off before (the first bounce off each wall is seen only
// once the ball comes back).
struct HopError {
  double rmse_m = 0.0;
  int frames = 0;
};
HopError error_in_wall_hops(const sim::SimOutput& s, const TrackerOptions& o, TrackerCounters* counters) {
  Tracker tracker(o);
  tracker.set_geometry(s.geometry);
  double sum2 = 0.0;
  int n = 0;
  bool hit_before[4] = {false, false, false, false};  // +x, -x, +y, -y
  int hop_wall = -1;
  for (const sim::SimPacket& p : s.packets) {
    tracker.add_frame(p.frame);
    const long row = s.truth.ball_at(p.frame.t_capture_s);
    if (row < 0) continue;
    const BallTruth& b = s.truth.balls[row];
    const bool near_x = std::abs(b.p_m.x()) > 5.5, near_y = std::abs(b.p_m.y()) > 4.0;
    const bool in_air = b.p_m.z() > 0.0215 + 0.005 && (near_x || near_y);  // the scenario kicks no chips
    if (!in_air) {
      if (hop_wall >= 0) hit_before[hop_wall] = true;
      hop_wall = -1;
      continue;
    }
    if (hop_wall < 0) hop_wall = near_x ? (b.p_m.x() > 0 ? 0 : 1) : (b.p_m.y() > 0 ? 2 : 3);
    if (!hit_before[hop_wall]) continue;
    const WorldState w = tracker.state_at(p.frame.t_capture_s);
    if (w.balls.empty()) continue;
    sum2 += (w.balls.front().p_F_m.head<2>() - b.p_m.head<2>()).squaredNorm();
    ++n;
  }
  if (counters) *counters = tracker.counters();
  return {n ? std::sqrt(sum2 / n) : 0.0, n};
}

TEST(Tracker, HopsOffTheWallsAreFollowedInTheAir) {
  sim::ScenarioOptions so = sim::scenario("passes", 4, 90.0);
  so.kick_speed_min_m_s = 3.0;  // hard passes: some miss and hit the wall
  so.wall_restitution = 0.5;
  so.wall_tangential_keep = 0.6;
  so.wall_hop_per_speed = 0.25;
  so.published_boundary_width_m = 0.3;  // the walls stand at 0.7 m
  const sim::SimOutput s = sim::run_scenario(so);
  TrackerOptions off;
  off.walls.enabled = false;
  TrackerCounters c;
  const HopError with = error_in_wall_hops(s, TrackerOptions{}, &c);
  const HopError without = error_in_wall_hops(s, off, nullptr);
  ASSERT_GT(with.frames, 20) << "the scenario should hit the walls hard a few times";
  EXPECT_GT(c.wall_hops, 1u);
  // Measured 6.0 against 23.5 mm over 208 frames (seeds 5-8: 7.5-11.2
  // against 22.7-23.7).
  EXPECT_LT(with.rmse_m, 0.5 * without.rmse_m) << with.rmse_m << " vs " << without.rmse_m << " m over "
                                               << with.frames << " frames in the air";
}

TEST(Tracker, FalseBallBurstsNeverTakeOverWhileTheBallIsSeen) {
  sim::ScenarioOptions o = sim::scenario("false-balls", 11, 40.0);
  const sim::SimOutput s = sim::run_scenario(o);
  const TrackRun r = track(s, s.packets);
  EXPECT_GT(r.counters.ball_tracks_created, 50u) << "the scenario should have many false balls";
  EXPECT_EQ(r.report.takeovers, r.report.placements);
  // Measured 96.1 %: the misses are a false burst starting while the real
  // ball is pushed and hidden by a robot (the quick hand-over rule takes it).
  EXPECT_GT(r.report.within_share(), 0.95);
}

TEST(Tracker, LateFramesAreFoldedInExactly) {
  // The same packets, once in capture order and once with some cameras'
  // packets delayed by up to 40 ms: the tracker must end in the same state.
  const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 5, 8.0));
  std::vector<sim::SimPacket> in_order = s.packets;
  std::stable_sort(in_order.begin(), in_order.end(), [](const auto& a, const auto& b) {
    return a.frame.t_capture_s < b.frame.t_capture_s;
  });
  std::vector<sim::SimPacket> shuffled = in_order;
  std::mt19937_64 rng(42);
  std::vector<std::pair<double, std::size_t>> arrival;
  for (std::size_t i = 0; i < shuffled.size(); ++i)
    arrival.emplace_back(shuffled[i].frame.t_capture_s + std::uniform_real_distribution<double>(0, 0.04)(rng), i);
  std::stable_sort(arrival.begin(), arrival.end());
  std::vector<sim::SimPacket> late;
  for (const auto& [t, i] : arrival) late.push_back(shuffled[i]);

  TrackerOptions o;
  const TrackRun a = track(s, in_order, o);
  const TrackRun b = track(s, late, o);
  EXPECT_GT(b.counters.late_frames_folded_in, 100u);
  EXPECT_EQ(b.counters.late_frames_dropped, 0u);
  ASSERT_EQ(a.final_state.balls.size(), b.final_state.balls.size());
  ASSERT_FALSE(a.final_state.balls.empty());
  // Exact up to rounding: capture times near 1.7e9 s carry ~2e-7 s of
  // floating-point resolution, and sums taken in another order round
  // differently; a micrometre bounds what that can move.
  constexpr double kRounding_m = 1e-6;
  EXPECT_LT((a.final_state.balls[0].p_F_m - b.final_state.balls[0].p_F_m).norm(), kRounding_m);
  ASSERT_EQ(a.final_state.robots.size(), b.final_state.robots.size());
  for (std::size_t i = 0; i < a.final_state.robots.size(); ++i)
    EXPECT_LT((a.final_state.robots[i].p_F_m - b.final_state.robots[i].p_F_m).norm(), kRounding_m);
}

TEST(Tracker, DuplicatePacketsFromASecondSenderAreIgnored) {
  const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 6, 5.0));
  std::vector<sim::SimPacket> doubled;
  for (const auto& p : s.packets) {
    doubled.push_back(p);
    doubled.push_back(p);
  }
  const TrackRun once = track(s, s.packets);
  const TrackRun twice = track(s, doubled);
  EXPECT_EQ(twice.counters.duplicate_frames, s.packets.size());
  EXPECT_EQ(once.counters.frames, twice.counters.frames);
  ASSERT_FALSE(once.final_state.balls.empty());
  EXPECT_LT((once.final_state.balls[0].p_F_m - twice.final_state.balls[0].p_F_m).norm(), 1e-12);
}

TEST(Tracker, BadDetectionsAreCountedAndTheGoodOnesKept) {
  const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 8, 5.0));
  std::vector<sim::SimPacket> bad = s.packets;
  std::size_t injected = 0;
  for (std::size_t i = 0; i < bad.size(); i += 7) {
    BallDetection nan_ball;
    nan_ball.p_F_m = Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 1.0);
    bad[i].frame.balls.push_back(nan_ball);
    RobotDetection far_robot;
    far_robot.p_F_m = Eigen::Vector2d(1e6, 0);
    bad[i].frame.robots.push_back(far_robot);
    RobotDetection bad_id;
    bad_id.id = 99;
    bad[i].frame.robots.push_back(bad_id);
    injected += 3;
  }
  const TrackRun clean = track(s, s.packets);
  const TrackRun dirty = track(s, bad);
  EXPECT_EQ(dirty.counters.invalid_detections, injected);
  ASSERT_FALSE(dirty.final_state.balls.empty());
  EXPECT_LT((clean.final_state.balls[0].p_F_m - dirty.final_state.balls[0].p_F_m).norm(), 1e-12);
}

TEST(Tracker, TimeJumpsResetAndTrackingResumes) {
  const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 9, 6.0));
  std::vector<sim::SimPacket> jumped = s.packets;
  // Vision restarts halfway: its clock goes back by an hour.
  for (std::size_t i = jumped.size() / 2; i < jumped.size(); ++i) jumped[i].frame.t_capture_s -= 3600.0;
  Tracker tracker;
  tracker.set_geometry(s.geometry);
  // After the restart, wherever the ball is on the field (in view), the
  // tracker has it again within half a second.
  const double t_restart = jumped[jumped.size() / 2].frame.t_capture_s;
  std::vector<double> errors;
  for (const auto& p : jumped) {
    tracker.add_frame(p.frame);
    const double t = p.frame.t_capture_s;
    if (tracker.has_pending() || t < t_restart + 0.5) continue;
    const long k = s.truth.ball_at(t + 3600.0);
    if (k < 0 || std::abs(s.truth.balls[k].p_m.x()) > 6.0 || std::abs(s.truth.balls[k].p_m.y()) > 4.5) continue;
    const WorldState w = tracker.state_at(t);
    ASSERT_FALSE(w.balls.empty());
    errors.push_back((w.balls[0].p_F_m.head<2>() - s.truth.balls[k].p_m.head<2>()).norm());
  }
  EXPECT_EQ(tracker.counters().time_jump_resets, 1u);
  ASSERT_GT(errors.size(), 50u);
  std::sort(errors.begin(), errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.005);
}

TEST(Tracker, FramesFromMoreCamerasThanItCanHoldAreCounted) {
  Tracker tracker;
  CameraFrame f;
  f.t_capture_s = 10.0;
  for (int cam = 0; cam < kMaxCameras + 3; ++cam) {
    f.camera_id = 100 + cam;
    f.frame_number = 1;
    tracker.add_frame(f);
  }
  tracker.flush();
  EXPECT_EQ(tracker.counters().unknown_camera_frames, 3u);
  EXPECT_EQ(tracker.counters().frames, static_cast<std::uint64_t>(kMaxCameras));
}

TEST(Tracker, StateCanBeAskedForAtAnyTime) {
  // Seed 1's first pass is kicked 0.95 s in.
  const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 1, 6.0));
  // Stop feeding at a moment the ball rolls fast and keeps rolling untouched
  // for the next 0.1 s (its truth velocity turns by less than 2 degrees), so
  // that the prediction has something to show.
  auto rolling_on = [&](double t) {
    const long a = s.truth.ball_at(t, 0.01), b = s.truth.ball_at(t + 0.1, 0.01);
    if (a < 0 || b < 0) return false;
    const Eigen::Vector3d va = s.truth.balls[a].v_m_s, vb = s.truth.balls[b].v_m_s;
    return va.head<2>().norm() > 1.0 && vb.head<2>().norm() > 0.5 && s.truth.balls[a].p_m.z() < 0.03 &&
           va.head<2>().normalized().dot(vb.head<2>().normalized()) > std::cos(2.0 * M_PI / 180.0);
  };
  Tracker tracker;
  tracker.set_geometry(s.geometry);
  bool stopped = false;
  for (const auto& p : s.packets) {
    tracker.add_frame(p.frame);
    // A few frames after the kick, so the tracker has seen it.
    if (p.frame.t_capture_s > s.packets.front().frame.t_capture_s + 1.1 && rolling_on(p.frame.t_capture_s)) {
      stopped = true;
      break;
    }
  }
  ASSERT_TRUE(stopped) << "the scenario has no fast roll";
  tracker.flush();
  const double t = tracker.time();
  // 0.1 s ahead, at a truth row's own time.
  const long k = s.truth.ball_at(t + 0.1, 0.01);
  ASSERT_GE(k, 0);
  const double dt = s.truth.balls[k].t_s - t;
  const WorldState now = tracker.state_at(t);
  const WorldState later = tracker.state_at(t + dt);
  ASSERT_FALSE(now.balls.empty());
  ASSERT_FALSE(later.balls.empty());
  // Predicting forward moves the ball along its velocity, a little less far
  // than at constant speed: it decelerates, by less than 5 m/s^2 (just
  // after the kick it still slides, at about 3.5 m/s^2).
  const Eigen::Vector2d moved = later.balls[0].p_F_m.head<2>() - now.balls[0].p_F_m.head<2>();
  const Eigen::Vector2d v = now.balls[0].v_F_m_s.head<2>();
  ASSERT_GT(v.norm(), 0.5);
  EXPECT_GT(moved.normalized().dot(v.normalized()), std::cos(0.5 * M_PI / 180.0));
  EXPECT_LE(moved.norm(), v.norm() * dt + 1e-9);
  EXPECT_GE(moved.norm(), v.norm() * dt - 0.5 * 5.0 * dt * dt);
  // And lands where the ball really is then.
  const double error_m = (later.balls[0].p_F_m.head<2>() - s.truth.balls[k].p_m.head<2>()).norm();
  std::printf("predicted %.3f s ahead of %.3f s (%.2f m/s): %.1f mm off the truth\n", dt, t, v.norm(), 1e3 * error_m);
  EXPECT_LT(error_m, 0.015);
  // Asking does not change the tracker.
  const WorldState again = tracker.state_at(t);
  EXPECT_EQ(now.balls[0].p_F_m, again.balls[0].p_F_m);
  EXPECT_EQ(now.balls[0].v_F_m_s, again.balls[0].v_F_m_s);
}

TEST(Tracker, LearnsTheRealDecelerationWhenThePublishedOneIsWrong) {
  sim::ScenarioOptions o = sim::scenario("passes", 12, 60.0);
  o.true_ball.acc_roll_m_s2 = -0.55;
  o.published_ball.acc_roll_m_s2 = -0.26;
  const sim::SimOutput s = sim::run_scenario(o);
  Tracker tracker;
  tracker.set_geometry(s.geometry);
  for (const auto& p : s.packets) tracker.add_frame(p.frame);
  tracker.flush();
  EXPECT_NEAR(tracker.ball_model().acc_roll_m_s2, -0.55, 0.05);
}

TEST(TrackerOptions, InvalidOptionsAreRejectedWithTheirName) {
  TrackerOptions o;
  o.balls.seen_gain = 1.5;
  try {
    Tracker t(o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("balls.seen_gain = 1.5"), std::string::npos) << e.what();
  }
  // Each bad value is rejected by its own name; the good ones pass.
  auto expect_rejected = [](TrackerOptions o, auto set, const std::string& name) {
    set(o);
    std::string why;
    EXPECT_FALSE(o.IsValid(&why)) << name;
    EXPECT_NE(why.find(name), std::string::npos) << why;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // A NaN overlap would silently switch the quick hand-over off.
  expect_rejected({}, [&](TrackerOptions& o) { o.balls.handover_overlap_s = nan; }, "balls.handover_overlap_s");
  expect_rejected({}, [](TrackerOptions& o) { o.balls.provisional_handover_s = -1.0; }, "balls.provisional_handover_s");
  expect_rejected({}, [&](TrackerOptions& o) { o.ball_filter.gap_min_s = nan; }, "ball_filter.gap_min_s");
  expect_rejected({}, [](TrackerOptions& o) { o.ball_filter.gap_accel_sigma_m_s2 = -0.5; },
                  "ball_filter.gap_accel_sigma_m_s2");
  expect_rejected({}, [](TrackerOptions& o) { o.balls.manoeuvre_gate_min_speed_m_s = -1.0; },
                  "balls.manoeuvre_gate_min_speed_m_s");
  expect_rejected({}, [&](TrackerOptions& o) { o.balls.unreachable_handover_s = nan; }, "balls.unreachable_handover_s");
  // 0 switches these off, and is valid.
  TrackerOptions off;
  off.balls.provisional_handover_s = 0.0;
  off.balls.unreachable_handover_s = 0.0;
  off.ball_filter.gap_accel_sigma_m_s2 = 0.0;
  std::string why;
  EXPECT_TRUE(off.IsValid(&why)) << why;
}

}  // namespace
}  // namespace vigil
