// The chip stage's take-off decision, driven step by step with one camera's
// ground projections of a real (simulated) chip.
#include "vigil/ssl/world/chip_stage.h"

#include "vigil/ssl/filters/ball_motion.h"
#include "vigil/ssl/filters/ground_projection.h"
#include "vigil/ssl/testing/chip_detect_options.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

namespace vigil {
namespace {

// The tracker's state around one ball slot (active), seen by one camera
// 4 m above (1, 2).
struct OneCameraWorld {
  TrackerOptions o;
  CameraRegistry cameras;
  TrackerData d;
  OneCameraWorld() {
    FieldGeometry geometry;
    geometry.cameras.emplace_back(0, Eigen::Vector3d(1.0, 2.0, 4.0), std::nullopt);
    cameras.set_calibration(geometry);
    d.balls[0].active = true;
  }
};

struct ChipRun {
  bool took_off = false;
  int frames = 0;
  double z_error_m = 0.0;  // of the flight's height at take-off
  TrackerCounters counters;
};

// A chip launched from the origin at (2, 0.5) m/s horizontally and 3 m/s up,
// seen at 60 Hz by one camera 4 m above (1, 2). Each step the rolling filter
// takes the ground projection (as the ball stage does before the chip test),
// then watch_for_chip decides. With push_robot, a robot stands against the
// rolling estimate all along, as if it pushed the ball.
// With report_height, the source reports the ball's centre (its height and
// the point below it) instead of the ground projection.
ChipRun run_chip(bool push_robot, bool report_height = false) {
  OneCameraWorld w;
  const TrackerOptions& o = w.o;
  const CameraRegistry& cameras = w.cameras;
  TrackerData& d = w.d;
  BallSlot& slot = d.balls[0];
  const double r = o.contact.ball_radius_m;
  const Eigen::Vector3d centre = cameras.centre(0);
  const Eigen::Vector3d p0(0.0, 0.0, r), v0(2.0, 0.5, 3.0);
  const double g = o.chips.filter.gravity_m_s2;

  ChipRun run;
  for (int k = 0; k < 30 && !run.took_off; ++k) {
    const TimeS t = k / 60.0;
    Eigen::Vector3d p = p0 + v0 * t;
    p.z() -= 0.5 * g * t * t;
    const Eigen::Vector2d seen = report_height ? Eigen::Vector2d(p.head<2>()) : ground_projection(p, centre, r);
    const double z_m = report_height ? p.z() : std::numeric_limits<double>::quiet_NaN();
    JoinedStep step;
    step.t_s = t;
    step.camera_mask = 1u;
    step.balls.push_back(JoinedBall{seen, o.cameras.max_confidence, z_m, 1u});
    step.ball_sightings.push_back(BallSighting{seen, 0, 0, z_m});
    if (k == 0) {
      slot.filter.init(seen, t, o.ball_filter);
    } else {
      slot.filter.predict(t, d.ball_model, o.ball_filter);
      slot.filter.update(slot.filter.innovation(seen, 1.0, o.ball_filter), o.ball_filter);
    }
    std::vector<RobotBody> bodies;
    if (push_robot) {
      RobotBody robot;
      robot.p_F_m = slot.filter.position() - Eigen::Vector2d(o.contact.robot_radius_m + r, 0.0);
      bodies.push_back(robot);
    }
    const ChipContext c{o, cameras, step, d, bodies};
    if (k == 0) start_chip_watch(c, slot);
    watch_for_chip(c, slot, 0);
    run.took_off = slot.flight.active;
    run.frames = k + 1;
    run.z_error_m = run.took_off ? std::abs(slot.flight.filter.position().z() - p.z()) : 0.0;
    run.counters = d.counters;
  }
  return run;
}

TEST(ChipStage, AChipSeenByOneCameraTakesOff) {
  const ChipRun run = run_chip(/*push_robot=*/false);
  EXPECT_TRUE(run.took_off);
  EXPECT_LE(run.frames, 20);
}

TEST(ChipStage, ABallAgainstARobotNeverTakesOff) {
  // The same sightings: a ball pushed along by a robot keeps its speed as a
  // chip's projection does, and is on the floor however well a parabola fits.
  EXPECT_FALSE(run_chip(/*push_robot=*/true).took_off);
}

TEST(ChipStage, AReportedHeightStartsAFlightAtOnce) {
  // The second frame is 49 mm up: the flight starts there, at the measured
  // height, without a chip test.
  const ChipRun run = run_chip(/*push_robot=*/false, /*report_height=*/true);
  EXPECT_TRUE(run.took_off);
  EXPECT_EQ(run.frames, 2);
  EXPECT_LT(run.z_error_m, 1e-3);
  EXPECT_EQ(run.counters.flights_from_heights, 1u);
  EXPECT_EQ(run.counters.chips_detected, 0u);
}

TEST(ChipStage, AFlightHitInTheAirStartsAgainFromTheMeasuredCentre) {
  // Reported heights: a ball flies, and at frame 12 (still in the air) a
  // robot sends it back the way it came. The flight goes on from the
  // measured centre instead of being lost and replaced by a new hypothesis.
  OneCameraWorld w;
  const TrackerOptions& o = w.o;
  const CameraRegistry& cameras = w.cameras;
  TrackerData& d = w.d;
  BallSlot& slot = d.balls[0];
  const double r = o.contact.ball_radius_m, g = o.chips.filter.gravity_m_s2;
  const Eigen::Vector3d p0(0.0, 0.0, r), v0(2.0, 0.5, 3.0);
  const double t_hit = 12 / 60.0;
  auto truth = [&](double t) {
    const double th = std::min(t, t_hit);
    Eigen::Vector3d p = p0 + v0 * th;
    p.z() -= 0.5 * g * th * th;
    if (t > t_hit) {  // after the hit: horizontal velocity reversed and halved, vertical kept
      const double dt = t - t_hit;
      const Eigen::Vector3d v(-1.0, -0.25, v0.z() - g * t_hit);
      p += v * dt;
      p.z() -= 0.5 * g * dt * dt;
    }
    return p;
  };
  double last_error = 1.0;
  for (int k = 0; k < 24; ++k) {
    const TimeS t = k / 60.0;
    const Eigen::Vector3d p = truth(t);
    JoinedStep step;
    step.t_s = t;
    step.camera_mask = 1u;
    step.balls.push_back(JoinedBall{p.head<2>(), o.cameras.max_confidence, p.z(), 1u});
    step.ball_sightings.push_back(BallSighting{p.head<2>(), 0, 0, p.z()});
    const ChipContext c{o, cameras, step, d, {}};
    if (slot.flight.active) {
      slot.seen_this_step = false;
      ASSERT_TRUE(predict_flight(c, slot)) << "landed at frame " << k;
      std::array<bool, 1> claimed{};
      associate_flights(c, claimed);
      EXPECT_TRUE(claimed[0]) << "frame " << k;
      ASSERT_TRUE(slot.flight.active) << "lost in the air at frame " << k;
      last_error = (slot.flight.filter.position() - p).norm();
    } else if (k == 0) {
      slot.filter.init(p.head<2>(), t, o.ball_filter);
      start_chip_watch(c, slot);
      watch_for_chip(c, slot, 0);
      slot.seen_this_step = true;
    } else {
      slot.filter.predict(t, d.ball_model, o.ball_filter);
      slot.filter.update(slot.filter.innovation(p.head<2>(), 1.0, o.ball_filter), o.ball_filter);
      watch_for_chip(c, slot, 0);
      slot.seen_this_step = true;
    }
    if (slot.seen_this_step) slot.t_last_seen_s = t;
  }
  EXPECT_EQ(d.counters.flights_from_heights, 1u);
  EXPECT_EQ(d.counters.flights_restarted, 1u);
  EXPECT_LT(last_error, 0.005);
}

// A hop longer than HopSightings holds is thinned by whole frames: every
// kept frame has both cameras' sightings, and they still span the hop.
TEST(ChipStage, HopSightingsThinWholeFramesAndSpanTheHop) {
  HopSightings h;
  for (int frame = 0; frame < 100; ++frame)
    for (int cam = 0; cam < 2; ++cam) h.add(frame / 60.0, Eigen::Vector2d(frame, cam), cam);
  ASSERT_LE(h.n, HopSightings::kCapacity);
  EXPECT_GE(h.n, HopSightings::kCapacity / 2);
  ASSERT_EQ(h.n % 2, 0);
  for (int k = 0; k < h.n; k += 2) {
    EXPECT_EQ(h.entries[k].t_s, h.entries[k + 1].t_s);
    EXPECT_EQ(h.entries[k].camera_slot, 0);
    EXPECT_EQ(h.entries[k + 1].camera_slot, 1);
  }
  EXPECT_EQ(h.entries[0].t_s, 0.0);
  EXPECT_GE(h.entries[h.n - 1].t_s, 96 / 60.0);
}

// Chips seen by two cameras that report no heights, braking in the air at
// 0.45 m/s^2 as grSim's do: each flight is followed from its true launch
// state by the chip stage (predict_flight, associate_flights) through its
// first bounce; each first hop, closed by the first sighting after the
// bounce, is fitted from its ground projections. After three hops the chip
// filter brakes at what they show.
TEST(ChipStage, FlightsSeenAsGroundProjectionsTeachTheBrakingInFlight) {
  TrackerOptions o;
  CameraRegistry cameras;
  FieldGeometry geometry;
  geometry.cameras.emplace_back(0, Eigen::Vector3d(3.0, 2.25, 4.0), std::nullopt);
  geometry.cameras.emplace_back(1, Eigen::Vector3d(-3.0, 2.25, 4.0), std::nullopt);
  cameras.set_calibration(geometry);
  TrackerData d;
  const double r = o.contact.ball_radius_m, g = o.chips.filter.gravity_m_s2, decel = 0.45;
  EXPECT_EQ(flight_filter_options(o, d).horizontal_decel_m_s2, 0.0);
  const Eigen::Vector3d launches[4][2] = {{{-1.0, 1.0, 0.0}, {3.0, 0.5, 3.0}},
                                          {{1.0, 2.0, 0.0}, {-2.5, 1.0, 2.5}},
                                          {{0.0, 3.0, 0.0}, {1.0, -3.0, 3.2}},
                                          {{-2.0, 2.5, 0.0}, {3.5, -1.0, 2.8}}};
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 0.003);
  TimeS t0 = 0.0;
  for (const auto& launch : launches) {
    // The truth: braked parabola to the floor, one bounce (the chip model's
    // damping), braked again.
    const Eigen::Vector3d p0(launch[0].x(), launch[0].y(), r), v0 = launch[1];
    const double t_land = 2.0 * v0.z() / g;
    auto hop = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& v, double tau) {
      Eigen::Vector3d q = p + v * tau;
      q.head<2>() -= 0.5 * decel * tau * tau * v.head<2>().normalized();
      q.z() -= 0.5 * g * tau * tau;
      return q;
    };
    Eigen::Vector3d p1 = hop(p0, v0, t_land);
    p1.z() = r;
    const Eigen::Vector2d v_xy = v0.head<2>() - decel * t_land * v0.head<2>().normalized();
    const Eigen::Vector3d v1(v_xy.x() * d.chip_model.damping_xy_first_hop, v_xy.y() * d.chip_model.damping_xy_first_hop,
                             v0.z() * d.chip_model.damping_z);
    auto truth = [&](double tau) { return tau <= t_land ? hop(p0, v0, tau) : hop(p1, v1, tau - t_land); };

    BallSlot& slot = d.balls[0];
    slot = BallSlot{};
    slot.active = true;
    ChipFilter::Vec6 x;
    x << p0, v0;
    slot.flight.active = true;
    slot.flight.filter.init_state(x, ChipFilter::Mat6::Identity() * 1e-4, t0, r);
    const int frames = static_cast<int>((t_land + 0.1) * 60.0);
    for (int k = 1; k <= frames; ++k) {
      const TimeS tau = k / 60.0;
      const Eigen::Vector3d p = truth(tau);
      JoinedStep step;
      step.t_s = t0 + tau;
      step.camera_mask = 3u;
      for (int cam = 0; cam < 2; ++cam) {
        const Eigen::Vector2d seen =
            ground_projection(p, cameras.centre(cam), r) + Eigen::Vector2d(noise(rng), noise(rng));
        step.balls.push_back(JoinedBall{seen, o.cameras.max_confidence, std::numeric_limits<double>::quiet_NaN(), 1u << cam});
        step.ball_sightings.push_back(BallSighting{seen, cam, cam, std::numeric_limits<double>::quiet_NaN()});
      }
      const ChipContext c{o, cameras, step, d, {}};
      if (!predict_flight(c, slot)) break;
      std::array<bool, 2> claimed{};
      associate_flights(c, claimed);
      ASSERT_TRUE(slot.flight.active) << "lost in the air at frame " << k;
    }
    t0 += 10.0;
  }
  std::printf("[projected flights] %d hops: braking %.3f +- %.3f m/s^2 (truth %.2f)\n", d.flight_decel.hops(),
              d.flight_decel.decel_m_s2(), d.flight_decel.along.standard_error(), decel);
  EXPECT_EQ(d.flight_decel.hops(), 4);
  EXPECT_NEAR(d.flight_decel.decel_m_s2(), decel, 0.05);
  EXPECT_NEAR(flight_filter_options(o, d).horizontal_decel_m_s2, d.flight_decel.decel_m_s2(), 1e-12);
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// One camera's ground sighting `seen` at t, as the step it makes; the ball
// stage's part: the rolling filter takes it (started by the first).
JoinedStep rolling_step(const TrackerOptions& o, const BallModelStraightTwoPhase& model, BallSlot& slot,
                        const Eigen::Vector2d& seen, TimeS t, bool first) {
  JoinedStep step;
  step.t_s = t;
  step.camera_mask = 1u;
  step.balls.push_back(JoinedBall{seen, o.cameras.max_confidence, std::numeric_limits<double>::quiet_NaN(), 1u});
  step.ball_sightings.push_back(BallSighting{seen, 0, 0, std::numeric_limits<double>::quiet_NaN()});
  if (first) {
    slot.filter.init(seen, t, o.ball_filter);
  } else {
    slot.filter.predict(t, model, o.ball_filter);
    slot.filter.update(slot.filter.innovation(seen, 1.0, o.ball_filter), o.ball_filter);
  }
  return step;
}

// The kick watch on one camera's ground projections: a ball rests at the
// origin for six frames, then is kicked (t = 5.5 frames), either chipped at
// (2, 0.5) m/s and 3 m/s up or along the floor at (3, 1) m/s sliding at
// grSim's -10 m/s^2 (the model in use says -14, as grSim publishes). The
// ball stage's part is played here: the rolling filter takes each
// projection, the first sighting after the kick starts the kick watch from
// where the ball was last seen, and watch_kick runs every step. Returns the
// frames after the kick until the ball flies (0: never within 30).
// first_mixed: the first frame after the kick at which the chip's parabola
// had a share of at least 5 % in the output (0: never before it flew);
// soft_min_sightings < 0: the option's default.
int kick_watch_frames(bool chipped, const ChipDetectOptions& detect, double* max_p_chip = nullptr,
                      int* first_mixed = nullptr, int soft_min_sightings = -1) {
  OneCameraWorld w;
  w.o.chips.detect = detect;
  if (soft_min_sightings >= 0) w.o.chips.soft_min_sightings = soft_min_sightings;
  if (first_mixed) *first_mixed = 0;
  const TrackerOptions& o = w.o;
  const CameraRegistry& cameras = w.cameras;
  TrackerData& d = w.d;
  d.ball_model.acc_slide_m_s2 = -14.0;
  d.ball_model.acc_roll_m_s2 = -0.7;
  d.ball_model.k_switch = 0.7;
  BallModelStraightTwoPhase truth = d.ball_model;
  truth.acc_slide_m_s2 = -10.0;
  BallSlot& slot = d.balls[0];
  slot.track_id = 1;
  d.primary = 0;
  const double r = o.contact.ball_radius_m, g = o.chips.filter.gravity_m_s2;
  const Eigen::Vector3d centre = cameras.centre(0);
  const double t_kick = 5.5 / 60.0;
  auto at = [&](double t) -> Eigen::Vector3d {
    const double tau = std::max(t - t_kick, 0.0);
    if (chipped) return Eigen::Vector3d(2.0 * tau, 0.5 * tau, r + 3.0 * tau - 0.5 * g * tau * tau);
    const BallMotion m = advance_ball(Eigen::Vector2d::Zero(), Eigen::Vector2d(3.0, 1.0), tau, truth, std::hypot(3.0, 1.0));
    return {m.p_m.x(), m.p_m.y(), r};
  };
  for (int k = 0; k < 36; ++k) {
    const TimeS t = k / 60.0;
    const Eigen::Vector2d seen = ground_projection(at(t), centre, r);
    const JoinedStep step = rolling_step(o, d.ball_model, slot, seen, t, /*first=*/k == 0);
    const ChipContext c{o, cameras, step, d, {}};
    if (t > t_kick && (k - 1) / 60.0 < t_kick) start_kick_watch(c, slot);
    watch_for_chip(c, slot, 0);  // keeps the hypothesis' own sightings (the speed before the kick)
    const std::array<bool, 1> claimed{false};
    watch_kick(c, claimed);
    if (slot.flight.active) return k - 5;
    if (max_p_chip) *max_p_chip = std::max(*max_p_chip, d.kick_watch.p_chip);
    if (first_mixed && *first_mixed == 0 && d.kick_watch.p_chip >= 0.05) *first_mixed = k - 5;
    slot.p_last_seen_m = seen;
    slot.t_last_seen_s = t;
  }
  return 0;
}


TEST(ChipStage, AKickedChipSeenByOneCameraFliesWithinEightFrames) {
  const int now = kick_watch_frames(/*chipped=*/true, ChipDetectOptions{});
  const int before = kick_watch_frames(/*chipped=*/true, testing::options_before_kicked_floor());
  std::printf("[kick watch, one camera] chip flies after %d frames (before the kicked floor hypothesis: %d)\n", now,
              before);
  EXPECT_GT(now, 0);
  EXPECT_LE(now, 8);  // measured: 8 frames, against 12 before
  EXPECT_LT(now, before);
}

TEST(ChipStage, AKickAlongTheFloorNeverFlies) {
  EXPECT_EQ(kick_watch_frames(/*chipped=*/false, ChipDetectOptions{}), 0);
}

// Before the chip test decides, the soft decision already finds the chip
// likely (the output mixes in its parabola), while a kick along the floor
// stays unlikely all along.
TEST(ChipStage, TheSoftDecisionFindsAChipLikelyBeforeTheTestAndAFloorKickUnlikely) {
  double p_chip = 0.0, p_floor = 0.0;
  EXPECT_GT(kick_watch_frames(/*chipped=*/true, ChipDetectOptions{}, &p_chip), 0);
  EXPECT_EQ(kick_watch_frames(/*chipped=*/false, ChipDetectOptions{}, &p_floor), 0);
  std::printf("[soft decision] largest chip probability before the test: chip %.3f, floor kick %.3f\n", p_chip,
              p_floor);
  EXPECT_GT(p_chip, 0.5);
  EXPECT_LT(p_floor, 0.05);
}

// A kick the rolling filter sees late: a ball rolls at 1.7 m/s straight
// towards the point below the camera and is kicked on at t = 10.5 frames,
// either chipped at 2.9 m/s and 2.1 m/s up (36 degrees: its projection
// there runs at about the speed it rolled with) or along the floor at 2.9
// m/s. The kick watch starts only six frames later, from the last sighting
// before then, as the ball stage does when the kick shows that late
// (chips_proj's chip at 18.95 s). Returns the frames after the watch
// started until the ball flies (0: never within 30).
int kick_seen_late_frames(bool chipped, double kick_lookback_s) {
  OneCameraWorld w;
  w.o.chips.kick_lookback_s = kick_lookback_s;
  const TrackerOptions& o = w.o;
  TrackerData& d = w.d;
  d.ball_model.acc_slide_m_s2 = -10.0;
  d.ball_model.acc_roll_m_s2 = -0.7;
  d.ball_model.k_switch = 0.7;
  BallSlot& slot = d.balls[0];
  slot.track_id = 1;
  d.primary = 0;
  const double r = o.contact.ball_radius_m, g = o.chips.filter.gravity_m_s2;
  const Eigen::Vector3d centre = w.cameras.centre(0);
  const Eigen::Vector2d start(-2.0, 2.0), dir(1.0, 0.0);  // the camera is above (1, 2)
  const double t_kick = 10.5 / 60.0, rolled = 1.7;
  const BallMotion at_kick = advance_ball(start, rolled * dir, t_kick, d.ball_model, rolled / d.ball_model.k_switch);
  auto at = [&](double t) -> Eigen::Vector3d {
    if (t < t_kick) {
      const BallMotion m = advance_ball(start, rolled * dir, t, d.ball_model, rolled / d.ball_model.k_switch);
      return {m.p_m.x(), m.p_m.y(), r};
    }
    const double tau = t - t_kick;
    if (chipped) {
      const Eigen::Vector2d p = at_kick.p_m + 2.9 * tau * dir;
      return {p.x(), p.y(), r + 2.1 * tau - 0.5 * g * tau * tau};
    }
    const BallMotion m = advance_ball(at_kick.p_m, 2.9 * dir, tau, d.ball_model, 2.9);
    return {m.p_m.x(), m.p_m.y(), r};
  };
  const int watch_from = 11 + 6;
  for (int k = 0; k < watch_from + 30; ++k) {
    const TimeS t = k / 60.0;
    const Eigen::Vector2d seen = ground_projection(at(t), centre, r);
    const JoinedStep step = rolling_step(o, d.ball_model, slot, seen, t, /*first=*/k == 0);
    const ChipContext c{o, w.cameras, step, d, {}};
    if (k == watch_from) start_kick_watch(c, slot);
    watch_for_chip(c, slot, 0);  // keeps the ball's own sightings, before the kick too
    const std::array<bool, 1> claimed{false};
    watch_kick(c, claimed);
    if (slot.flight.active) return std::max(k - watch_from, 1);
    slot.p_last_seen_m = seen;
    slot.t_last_seen_s = t;
  }
  return 0;
}

// The launch is looked for before the frame the kick was seen in: the chip
// flies within a few frames of the late watch, and not at all without the
// look back (its launch point is then in the air); a kick along the floor
// seen as late never flies.
TEST(ChipStage, AChipWhoseKickIsSeenLateFliesFromItsTrueLaunch) {
  const int with = kick_seen_late_frames(/*chipped=*/true, 0.12);
  const int without = kick_seen_late_frames(/*chipped=*/true, 0.0);
  std::printf("[late kick] the chip flies %d frames after the watch starts (without the look back: %d, 0 never)\n",
              with, without);
  EXPECT_GT(with, 0);
  EXPECT_LE(with, 7);  // measured: 6 frames, against 12 without the look back
  EXPECT_TRUE(without == 0 || without > with);
  EXPECT_EQ(kick_seen_late_frames(/*chipped=*/false, 0.12), 0);
}

// The soft decision runs from the kick's third sighting, before the test
// has the five it needs: the chip's parabola is mixed into the output two
// frames earlier than when the soft decision waited for the test's count
// (measured: from frame 3 with 9 %, 19 % at frame 4, against nothing before
// frame 5; no share of the prior is known yet, so it starts at even odds).
TEST(ChipStage, TheSoftDecisionStartsFromTheThirdSighting) {
  int early = 0, late = 0;
  EXPECT_GT(kick_watch_frames(/*chipped=*/true, ChipDetectOptions{}, nullptr, &early), 0);
  EXPECT_GT(kick_watch_frames(/*chipped=*/true, ChipDetectOptions{}, nullptr, &late, /*soft_min_sightings=*/5), 0);
  std::printf("[soft decision] the parabola is mixed in from frame %d after the kick (%d waiting for five)\n", early,
              late);
  EXPECT_GT(early, 0);
  EXPECT_LE(early, 3);
  EXPECT_LT(early, late);
  double p_floor = 0.0;
  EXPECT_EQ(kick_watch_frames(/*chipped=*/false, ChipDetectOptions{}, &p_floor), 0);
  EXPECT_LT(p_floor, 0.05);
}

TEST(ChipStage, TheShareOfKicksThatWereChipsStaysAwayFromZeroAndOne) {
  KickOutcomes k;
  EXPECT_DOUBLE_EQ(k.chip_share(), 0.5);
  k.chips = 3;
  k.floor = 1;
  EXPECT_DOUBLE_EQ(k.chip_share(), 4.0 / 6.0);
  k.chips = 0;
  k.floor = 1000;
  EXPECT_DOUBLE_EQ(k.chip_share(), 0.02);
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// A ball kicked along the floor at speed_m_s in +x from rest at the origin,
// sliding at -10 m/s^2 down to k_switch (0.7) of its speed, then rolling;
// one camera, sightings with 3 mm of noise (seeded). The kick watch runs
// until it ends and learns from the kick (learn_slide). Returns the acc_slide
// in use afterwards; d carries what was learned before.
double acc_slide_after_floor_kick(TrackerData& d, double speed_m_s, unsigned seed) {
  OneCameraWorld w;
  w.d = d;
  const TrackerOptions& o = w.o;
  BallModelStraightTwoPhase truth = w.d.ball_model;
  truth.acc_slide_m_s2 = -10.0;
  BallSlot& slot = w.d.balls[0];
  slot = BallSlot{};
  slot.active = true;
  slot.track_id = 1;
  w.d.primary = 0;
  w.d.kick_watch = KickWatch{};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.003);
  const double t_kick = 5.5 / 60.0;
  for (int k = 0; k < 40; ++k) {
    const TimeS t = k / 60.0;
    const double tau = std::max(t - t_kick, 0.0);
    const BallMotion m = advance_ball(Eigen::Vector2d::Zero(), Eigen::Vector2d(speed_m_s, 0.0), tau, truth, speed_m_s);
    const Eigen::Vector2d seen = m.p_m + Eigen::Vector2d(noise(rng), noise(rng));
    const JoinedStep step = rolling_step(o, w.d.ball_model, slot, seen, t, /*first=*/k == 0);
    const ChipContext c{o, w.cameras, step, w.d, {}};
    if (t > t_kick && (k - 1) / 60.0 < t_kick) start_kick_watch(c, slot);
    watch_for_chip(c, slot, 0);
    const std::array<bool, 1> claimed{false};
    watch_kick(c, claimed);
    if (slot.flight.active) break;  // noise taken for a chip: nothing learned
    slot.p_last_seen_m = seen;
    slot.t_last_seen_s = t;
  }
  d.slide = w.d.slide;
  d.ball_model.acc_slide_m_s2 = w.d.ball_model.acc_slide_m_s2;
  return d.ball_model.acc_slide_m_s2;
}

TrackerData learning_world() {
  TrackerData d;
  d.ball_model.acc_slide_m_s2 = -14.0;  // published (grSim's), wrong
  d.ball_model.acc_roll_m_s2 = -0.7;
  d.ball_model.k_switch = 0.7;
  return d;
}

// A fast kick slides for over 100 ms: its sightings determine the slide,
// and five such kicks teach the model the truth.
TEST(ChipStage, LongSlidesTeachTheSlideDeceleration) {
  TrackerData d = learning_world();
  for (unsigned seed = 1; seed <= 5; ++seed) acc_slide_after_floor_kick(d, 5.0, seed);
  ASSERT_GE(d.slide.kicks(), TrackerOptions{}.chips.learn_slide_after);
  // (The kick is half a frame before the first sighting: the fit starts the
  // slide at the kick instant, chip_fit.h fit_slide_from_kick.)
  EXPECT_NEAR(d.ball_model.acc_slide_m_s2, -10.0, 0.3);
  EXPECT_GT(std::abs(d.ball_model.acc_slide_m_s2 + 14.0), 2.0);  // off the published value
}

// A kick at 1.6 m/s slides for 48 ms (three frames) before it rolls: the
// fit's chi2 hardly changes over several m/s^2 and its minimum is noise.
// Such kicks must not move what the long slides taught.
TEST(ChipStage, ShortSlidesDoNotMoveTheLearnedSlideDeceleration) {
  TrackerData d = learning_world();
  for (unsigned seed = 1; seed <= 5; ++seed) acc_slide_after_floor_kick(d, 5.0, seed);
  const double learned = d.ball_model.acc_slide_m_s2;
  double largest_move = 0.0;  // by one short kick
  for (unsigned seed = 100; seed < 112; ++seed) {
    const double before = d.ball_model.acc_slide_m_s2;
    largest_move = std::max(largest_move, std::abs(acc_slide_after_floor_kick(d, 1.6, seed) - before));
  }
  std::printf("[learn_slide] after 5 long slides %.2f m/s^2, after 12 short ones too %.2f m/s^2 (%d kicks counted, "
              "largest move by one %.2f m/s^2)\n",
              learned, d.ball_model.acc_slide_m_s2, d.slide.kicks(), largest_move);
  EXPECT_LT(largest_move, 0.2);
  EXPECT_NEAR(d.ball_model.acc_slide_m_s2, learned, 0.2);
}

}  // namespace
}  // namespace vigil
