#include "vigil/ssl/eval/lost_frames.h"

#include "vigil/ssl/sim/ssl_scenario.h"
#include "vigil/ssl/testing/vision_scene.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <set>

namespace vigil {
namespace {

using testing::kDt60;

struct Capture {
  VisionInputs inputs;
  GroundTruth truth;
};

// A 20 s synthetic capture, in memory: geometry first (and every 3 s, as
// SSL-Vision sends it), then every packet in receive order.
const Capture& capture() {
  static const Capture c = [] {
    const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 7, 20.0));
    Capture out;
    out.truth = s.truth;
    double next_geometry_s = -1e300;
    for (const sim::SimPacket& p : s.packets) {
      if (p.frame.t_capture_s >= next_geometry_s) {
        VisionInput g;
        g.receive_time_ns = p.receive_time_ns;
        g.geometry = s.geometry;
        out.inputs.inputs.push_back(std::move(g));
        next_geometry_s = p.frame.t_capture_s + 3.0;
      }
      VisionInput in;
      in.receive_time_ns = p.receive_time_ns;
      in.frame = p.frame;
      out.inputs.inputs.push_back(std::move(in));
    }
    return out;
  }();
  return c;
}

LostFramesExperiment experiment(LostFramesOptions o = {}) {
  return LostFramesExperiment(capture().inputs, capture().truth, TrackerOptions{}, o);
}

void expect_same(const ErrorStats& a, const ErrorStats& b) {
  EXPECT_EQ(a.n, b.n);
  EXPECT_EQ(a.rmse, b.rmse);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.median, b.median);
  EXPECT_EQ(a.p95, b.p95);
  EXPECT_EQ(a.max, b.max);
}

void expect_same(const LostFramesRunScore& a, const LostFramesRunScore& b) {
  expect_same(a.deleted, b.deleted);
  expect_same(a.all, b.all);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.deleted_frames, b.deleted_frames);
  EXPECT_EQ(a.missing, b.missing);
  EXPECT_EQ(a.within, b.within);
  EXPECT_EQ(a.within_deleted, b.within_deleted);
}

// A hand-made capture whose floor is known: one camera at 60 Hz that sees
// the ball exactly where the truth has it, on a 12 x 9 m field with 0.3 m
// of boundary (walls at x = +-6.3 m, y = +-4.8 m).
constexpr double kBraking = 2.5;  // m/s^2, always
constexpr double kWallY = 4.8, kBallRadius = 0.0215;

struct Ball2 {
  Eigen::Vector2d p = Eigen::Vector2d::Zero(), v = Eigen::Vector2d::Zero();
};

// Constant braking until the ball rests: the motion the floor continues.
void roll(Ball2& b, double dt) {
  const double speed = b.v.norm();
  if (speed == 0.0) return;
  const double moving = std::min(dt, speed / kBraking);
  b.p += b.v / speed * (speed * moving - 0.5 * kBraking * moving * moving);
  b.v *= std::max(0.0, speed - kBraking * moving) / speed;
}

struct KnownCapture {
  VisionInputs inputs;
  GroundTruth truth;
  std::vector<Ball2> untouched;  // from frame 33 on: the ball as if the touch before frame 34 had not happened
  std::size_t bounce = 0;        // the first frame after the wall bounce
};

// At rest at (0, 3.9) up to frame 19; kicked along +x before frame 20 (1
// m/s: it would stop 0.2 m further on, at frame 43); touched towards the
// +y wall before frame 34 (2.5 m/s); bounces off the wall (velocity
// reversed and halved) about frame 61; rests again.
KnownCapture known_capture() {
  KnownCapture c;
  VisionInput g;
  g.receive_time_ns = 0;
  g.geometry = FieldGeometry{};
  g.geometry->field_length_m = 12.0;
  g.geometry->field_width_m = 9.0;
  g.geometry->boundary_width_m = 0.3;
  c.inputs.inputs.push_back(g);
  Ball2 ball, ghost;
  ball.p = Eigen::Vector2d(0.0, 3.9);
  for (std::size_t k = 0; k < 120; ++k) {
    const double t = 10.0 + static_cast<double>(k) * kDt60;
    BallTruth bt;
    bt.frame_number = static_cast<std::uint32_t>(k);
    bt.t_s = t;
    bt.p_m << ball.p, kBallRadius;
    bt.v_m_s << ball.v, 0.0;
    c.truth.balls.push_back(bt);
    VisionInput in;
    in.receive_time_ns = static_cast<TimeNs>(std::llround((t + 0.005) * 1e9));
    CameraFrame f;
    f.frame_number = bt.frame_number;
    f.t_capture_s = t;
    f.t_sent_s = t + 0.001;
    BallDetection d;
    d.p_F_m = ball.p;
    f.balls.push_back(d);
    in.frame = f;
    c.inputs.inputs.push_back(std::move(in));
    if (k == 33) ghost = ball;
    if (k >= 33) c.untouched.push_back(ghost);
    // On to the next frame.
    if (k == 19) ball.v = Eigen::Vector2d(1.0, 0.0);
    if (k == 33) ball.v = Eigen::Vector2d(0.0, 2.5);
    roll(ball, kDt60);
    roll(ghost, kDt60);
    if (ball.p.y() > kWallY - kBallRadius) {
      ball.p.y() = 2 * (kWallY - kBallRadius) - ball.p.y();
      ball.v.y() *= -0.5;
      c.bounce = k + 1;
    }
  }
  return c;
}

TEST(LostFrames, FramesAreTheTruthInstantsOfTheCapture) {
  const LostFramesExperiment e = experiment();
  // The passes scenario's cameras are synchronised: one truth row per frame,
  // and each of the 4 cameras' packets falls on one of them.
  EXPECT_EQ(e.frames(), capture().truth.balls.size());
  for (std::size_t i = 1; i < e.frames(); ++i) EXPECT_LT(e.frame_time(i - 1), e.frame_time(i));
}

TEST(LostFrames, EveryMethodScoresWithoutLoss) {
  const LostFramesRun r = experiment().run_once(0.0, 1);
  EXPECT_TRUE(r.deleted.empty());
  for (const LostFramesRunScore* s : {&r.vigil, &r.baseline, &r.floor, &r.floor_noisy}) {
    EXPECT_EQ(s->deleted_frames, 0u);
    EXPECT_EQ(s->deleted.n, 0u);
    EXPECT_GT(s->all.n, s->frames * 9 / 10);
    EXPECT_LT(s->all.median, 0.02);
    EXPECT_GT(s->within_share(), 0.9);
  }
  // The summary of runs without deleted frames has no deleted-frame error.
  const LostFramesSummary sum = summarize_runs({&r.vigil});
  EXPECT_TRUE(std::isnan(sum.rmse_deleted_m));
  EXPECT_FALSE(std::isnan(sum.rmse_all_m));
  EXPECT_EQ(sum.rmse_all_std_m, 0.0);
}

TEST(LostFrames, DeletesExactlyTheRoundedShare) {
  const LostFramesExperiment e = experiment();
  const std::size_t n = e.frames();
  for (double p : {0.0, 0.05, 0.3, 0.5, 0.77, 0.95, 1.0}) {
    const std::vector<std::size_t> d = e.choose_deleted(p, 42);
    const auto want = static_cast<std::size_t>(std::llround(p * static_cast<double>(n)));
    ASSERT_EQ(d.size(), want) << "share " << p;
    EXPECT_EQ(std::set<std::size_t>(d.begin(), d.end()).size(), want);  // distinct
    if (!d.empty()) {
      EXPECT_LT(d.back(), n);
    }
  }
  const LostFramesRun r = e.run_once(0.5, 3);
  const auto half = static_cast<std::size_t>(std::llround(0.5 * static_cast<double>(n)));
  EXPECT_EQ(r.deleted.size(), half);
  EXPECT_EQ(r.vigil.deleted_frames, half);
  EXPECT_EQ(r.baseline.deleted_frames, half);
  EXPECT_EQ(r.floor.deleted_frames, half);
  EXPECT_EQ(r.vigil.frames, n);
  EXPECT_EQ(r.floor.frames, n);
  EXPECT_EQ(r.floor_noisy.deleted_frames, half);
  EXPECT_EQ(r.floor_noisy.frames, n);
}

TEST(LostFrames, VigilBeatsHoldingTheLastPositionOnDeletedFrames) {
  // The paper's measure, the average error on the deleted frames, over
  // every frame of the capture.
  LostFramesOptions o;
  o.shares = {0.5, 0.9};
  o.runs = 3;
  const LostFramesResult r = experiment(o).run();
  ASSERT_EQ(r.shares.size(), 2u);
  for (const LostFramesShareResult& s : r.shares) {
    EXPECT_LT(s.vigil.mean_deleted_m, s.baseline.mean_deleted_m) << "share " << s.share;
    EXPECT_GT(s.vigil.within_share, s.baseline.within_share) << "share " << s.share;
    EXPECT_EQ(s.vigil.runs, 3);
  }
  // The RMSE is dominated by the few frames after a placement (the ball
  // moved by hand: holding the last detection follows at once, the tracker
  // waits for the new ball to be confirmed); without them vigil wins on it
  // as well.
  EXPECT_GT(r.placements, 0u);
  o.skip_after_placement_s = 1.0;
  const LostFramesResult q = experiment(o).run();
  EXPECT_LT(q.scored_frames, q.frames);
  for (const LostFramesShareResult& s : q.shares) {
    EXPECT_LT(s.vigil.rmse_deleted_m, s.baseline.rmse_deleted_m) << "share " << s.share;
    EXPECT_LT(s.vigil.mean_deleted_m, s.baseline.mean_deleted_m) << "share " << s.share;
  }
}

TEST(LostFrames, SameSeedSameResult) {
  const LostFramesExperiment e = experiment();
  const LostFramesRun a = e.run_once(0.7, 11), b = e.run_once(0.7, 11), c = e.run_once(0.7, 12);
  EXPECT_EQ(a.deleted, b.deleted);
  expect_same(a.vigil, b.vigil);
  expect_same(a.baseline, b.baseline);
  expect_same(a.floor, b.floor);
  EXPECT_NE(a.deleted, c.deleted);

  // The whole experiment does not depend on the thread count either.
  LostFramesOptions o;
  o.shares = {0.0, 0.6};
  o.runs = 3;
  o.base_seed = 5;
  LostFramesOptions o2 = o;
  o2.threads = 3;
  const LostFramesResult r1 = experiment(o).run(), r2 = experiment(o2).run();
  ASSERT_EQ(r1.all_runs.size(), 6u);
  ASSERT_EQ(r2.all_runs.size(), 6u);
  for (std::size_t k = 0; k < r1.all_runs.size(); ++k) {
    EXPECT_EQ(r1.all_runs[k].seed, r2.all_runs[k].seed);
    EXPECT_EQ(r1.all_runs[k].deleted, r2.all_runs[k].deleted);
    expect_same(r1.all_runs[k].vigil, r2.all_runs[k].vigil);
    expect_same(r1.all_runs[k].baseline, r2.all_runs[k].baseline);
    expect_same(r1.all_runs[k].floor, r2.all_runs[k].floor);
  }
  EXPECT_EQ(lost_frames_csv(r1), lost_frames_csv(r2));
  nlohmann::json j1 = nlohmann::json::parse(lost_frames_json(r1, "x")),
                 j2 = nlohmann::json::parse(lost_frames_json(r2, "x"));
  j1.erase("wall_s");
  j2.erase("wall_s");
  EXPECT_EQ(j1, j2);
  // Run r of a share has seed base_seed + r.
  EXPECT_EQ(r1.all_runs[4].seed, 6u);
}

TEST(LostFrames, ProgressCountsEveryRun) {
  LostFramesOptions o;
  o.shares = {0.1, 0.2};
  o.runs = 2;
  std::size_t calls = 0, last = 0, total_seen = 0;
  experiment(o).run([&](std::size_t done, std::size_t total) {
    ++calls;
    last = done;
    total_seen = total;
  });
  EXPECT_EQ(calls, 4u);
  EXPECT_EQ(last, 4u);
  EXPECT_EQ(total_seen, 4u);
}

TEST(LostFrames, CsvHasTheDocumentedColumns) {
  LostFramesOptions o;
  o.shares = {0.0, 0.5};
  o.runs = 2;
  const std::string csv = lost_frames_csv(experiment(o).run());
  EXPECT_EQ(csv.rfind("share,method,runs,rmse_deleted_m,mean_deleted_m,rmse_all_m,median_all_m,p95_all_m,"
                      "within_100mm,rmse_all_std_m",
                      0),
            0u);
  EXPECT_NE(csv.find("\n0.0000,vigil,2,nan,nan,"), std::string::npos);
  EXPECT_NE(csv.find("\n0.5000,hold_last,2,"), std::string::npos);
  // The floor's rows come third, so that readers of the first two keep working.
  EXPECT_NE(csv.find("\n0.0000,floor,2,nan,nan,"), std::string::npos);
  EXPECT_LT(csv.find("\n0.5000,hold_last,"), csv.find("\n0.5000,floor,"));
  // The noisy floor's fourth.
  EXPECT_NE(csv.find("\n0.0000,floor_noisy,2,nan,nan,"), std::string::npos);
  EXPECT_LT(csv.find("\n0.5000,floor,"), csv.find("\n0.5000,floor_noisy,"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * 4);
}

TEST(LostFrames, JsonAndSeriesHaveTheFloor) {
  LostFramesOptions o;
  o.shares = {0.5};
  o.runs = 2;
  const LostFramesExperiment e = experiment(o);
  const nlohmann::json j = nlohmann::json::parse(lost_frames_json(e.run(), "sim"));
  ASSERT_EQ(j["shares"].size(), 1u);
  for (const char* m : {"vigil", "hold_last", "floor", "floor_noisy"})
    EXPECT_TRUE(j["shares"][0][m]["rmse_deleted_m"].is_number()) << m;
  EXPECT_EQ(j["floor_events"].get<std::size_t>(), e.floor_events());
  EXPECT_TRUE(j["floor_geometry"].get<bool>());

  std::vector<LostFramesSeriesRow> series;
  e.run_once(0.5, 1, &series);
  const std::string csv = lost_frames_series_csv(series);
  // The old columns first, in their order; the floors' appended.
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t_s,deleted,scored,truth_x_m,truth_y_m,vigil_x_m,vigil_y_m,vigil_error_m,hold_x_m,hold_y_m,"
            "hold_error_m,floor_x_m,floor_y_m,floor_error_m,floor_noisy_x_m,floor_noisy_y_m,floor_noisy_error_m");
  const std::string row = csv.substr(csv.find('\n') + 1, csv.find('\n', csv.find('\n') + 1) - csv.find('\n') - 1);
  EXPECT_EQ(std::count(row.begin(), row.end(), ','), 16) << row;
}

TEST(LostFrames, FloorOfAKnownCapture) {
  const KnownCapture c = known_capture();
  ASSERT_GT(c.bounce, 50u);
  ASSERT_LT(c.bounce, 110u);
  const LostFramesExperiment e(c.inputs, c.truth, TrackerOptions{});
  ASSERT_EQ(e.frames(), 120u);
  // The kick and the touch; the bounce at the wall is no event.
  EXPECT_TRUE(e.floor_geometry());
  EXPECT_EQ(e.floor_events(), 2u);
  EXPECT_EQ(e.floor_wall_bounces(), 1u);
  // Without the wall margin, the bounce is a third event.
  LostFramesOptions no_margin;
  no_margin.floor_wall_margin_m = 0.0;
  EXPECT_EQ(LostFramesExperiment(c.inputs, c.truth, TrackerOptions{}, no_margin).floor_events(), 3u);

  std::vector<std::size_t> deleted = {0};
  for (std::size_t k = 20; k <= 24; ++k) deleted.push_back(k);  // the kick unseen
  for (std::size_t k = 31; k <= 47; ++k) deleted.push_back(k);  // the touch unseen, and where the ball would stop
  for (std::size_t k = c.bounce - 3; k <= c.bounce + 3; ++k) deleted.push_back(k);  // the bounce unseen
  std::vector<LostFramesSeriesRow> series;
  const LostFramesRun run = e.run_deleted(deleted, &series);
  ASSERT_EQ(series.size(), 120u);
  EXPECT_EQ(run.deleted.size(), deleted.size());

  // Nothing seen before frame 0: no estimate, as for the others.
  EXPECT_FALSE(series[0].floor_has);
  EXPECT_FALSE(series[0].baseline_has);
  EXPECT_EQ(run.floor.missing, 1u);
  EXPECT_EQ(run.floor.missing_deleted, 1u);
  for (std::size_t k = 1; k < 120; ++k) {
    const LostFramesSeriesRow& r = series[k];
    ASSERT_TRUE(r.floor_has) << k;
    const double error = (r.floor_m - r.truth_m).norm();
    if (k >= 20 && k <= 24) {
      // The ball kicked at a deleted frame: the floor keeps it at rest
      // where it was, so its error is the kick's displacement.
      EXPECT_NEAR(r.floor_m.x(), 0.0, 1e-12) << k;
      EXPECT_NEAR(r.floor_m.y(), 3.9, 1e-12) << k;
      EXPECT_GT(error, 0.001) << k;
      EXPECT_NEAR(error, (r.truth_m - Eigen::Vector2d(0.0, 3.9)).norm(), 1e-12) << k;
    } else if (k >= 34 && k <= 47) {
      // Touched at a deleted frame: the kick's rolling continued, braking as
      // it did, and stopped 0.2 m from the kick spot.
      const Eigen::Vector2d want = c.untouched[k - 33].p;
      EXPECT_NEAR(r.floor_m.x(), want.x(), 1e-9) << k;
      EXPECT_NEAR(r.floor_m.y(), want.y(), 1e-9) << k;
      EXPECT_GT(error, 0.01) << k;
      if (k >= 44) {
        EXPECT_NEAR(r.floor_m.x(), 0.2, 1e-9) << k;
      }
    } else {
      // No event unseen (and the bounce is none): the truth itself.
      EXPECT_EQ(error, 0.0) << k;
    }
  }
  EXPECT_EQ(run.floor.deleted.n, deleted.size() - 1);
  // Without the wall margin the bounce is an event, which the floor does
  // not foresee: it goes on through the wall until the ball is seen again.
  std::vector<LostFramesSeriesRow> strict;
  LostFramesExperiment(c.inputs, c.truth, TrackerOptions{}, no_margin).run_deleted(deleted, &strict);
  for (std::size_t k = c.bounce - 3; k < c.bounce; ++k) EXPECT_EQ((strict[k].floor_m - strict[k].truth_m).norm(), 0.0);
  for (std::size_t k = c.bounce; k <= c.bounce + 3; ++k) {
    EXPECT_GT((strict[k].floor_m - strict[k].truth_m).norm(), 0.001) << k;
    EXPECT_GT(strict[k].floor_m.y(), strict[k].truth_m.y()) << k;
  }
  EXPECT_EQ((strict[c.bounce + 4].floor_m - strict[c.bounce + 4].truth_m).norm(), 0.0);
}

// Events of the floor that are a moving ball bouncing off a robot (not a
// kick: the simulator kicks only balls slower than 0.3 m/s).
std::vector<std::size_t> robot_bounces(const LostFramesExperiment& e) {
  const GroundTruth& truth = capture().truth;
  std::vector<std::size_t> out;
  for (std::size_t k = 1; k < e.frames(); ++k) {
    if (!e.floor_event(k)) continue;
    const long a = truth.ball_at(e.frame_time(k - 1)), b = truth.ball_at(e.frame_time(k));
    if (a < 0 || b < 0) continue;
    const BallTruth& before = truth.balls[static_cast<std::size_t>(a)];
    if (before.v_m_s.head<2>().norm() < 0.5) continue;
    const Eigen::Vector2d ball = truth.balls[static_cast<std::size_t>(b)].p_m.head<2>();
    const auto [first, last] = truth.robots_at(e.frame_time(k));
    for (std::size_t r = first; r < last; ++r)
      if ((truth.robots[r].p_m - ball).norm() < 0.09 + 0.0215 + 0.05) {  // robot and ball radius, and a margin
        out.push_back(k);
        break;
      }
  }
  return out;
}

TEST(LostFrames, FloorIsNeverWorseThanVigilWhereItCannotForesee) {
  // The floor knows the truth except the events it has not seen; a tracker
  // cannot know them either, with one exception: a ball that bounces off a
  // robot that the tracker sees (robots are never deleted). vigil models
  // such bounces, with the very law the simulator uses
  // (ssl/world/ball_robot_contact.h), and so foresees them better than the
  // floor, which counts every velocity change as an event. Over this
  // capture's 5 runs at 70 %, placements not scored, the floor's RMSE on
  // the deleted frames is 22.5 mm against vigil's 18.9 mm, all of the
  // difference in the frames after the bounce at 4.2 s; without them the
  // floor is below vigil, as it must be (15.9 mm against 18.9 mm, 99.40 %
  // against 99.31 % within 100 mm).
  LostFramesOptions o;
  o.shares = {0.7};
  o.runs = 5;
  o.skip_after_placement_s = 1.0;
  const LostFramesExperiment e = experiment(o);
  const std::vector<std::size_t> bounces = robot_bounces(e);
  ASSERT_FALSE(bounces.empty());  // else this test shows nothing
  double floor_rmse = 0, vigil_rmse = 0, floor_within = 0, vigil_within = 0;
  for (int run = 0; run < o.runs; ++run) {
    std::vector<LostFramesSeriesRow> series;
    e.run_once(0.7, o.base_seed + static_cast<std::uint64_t>(run), &series);
    double floor_ss = 0, vigil_ss = 0;
    std::size_t deleted = 0, scored = 0, floor_in = 0, vigil_in = 0;
    long kept = -1;  // every frame of this capture has a ball detection
    for (std::size_t i = 0; i < series.size(); ++i) {
      const LostFramesSeriesRow& r = series[i];
      if (!r.deleted) kept = static_cast<long>(i);
      const bool after_bounce = std::any_of(bounces.begin(), bounces.end(), [&](std::size_t k) {
        return static_cast<long>(k) > kept && k <= i;
      });
      if (!r.scored || after_bounce) continue;
      ++scored;
      const double fe = r.floor_has ? (r.floor_m - r.truth_m).norm() : 1e9;
      const double ve = r.vigil_has ? (r.vigil_m - r.truth_m).norm() : 1e9;
      floor_in += fe <= 0.1 ? 1 : 0;
      vigil_in += ve <= 0.1 ? 1 : 0;
      if (r.deleted && r.floor_has && r.vigil_has) {
        ++deleted;
        floor_ss += fe * fe;
        vigil_ss += ve * ve;
      }
    }
    ASSERT_GT(deleted, 0u);
    floor_rmse += std::sqrt(floor_ss / static_cast<double>(deleted)) / o.runs;
    vigil_rmse += std::sqrt(vigil_ss / static_cast<double>(deleted)) / o.runs;
    floor_within += static_cast<double>(floor_in) / static_cast<double>(scored) / o.runs;
    vigil_within += static_cast<double>(vigil_in) / static_cast<double>(scored) / o.runs;
  }
  EXPECT_LE(floor_rmse, vigil_rmse);
  EXPECT_GE(floor_within, vigil_within);
  EXPECT_GT(floor_rmse, 0.0);  // kicks fall on deleted frames

  // With placements scored, and over every frame, the floor is below vigil
  // and the hold-last baseline (vigil waits for a placed ball to be
  // confirmed, the floor follows it at the first detection).
  o.skip_after_placement_s = 0.0;
  o.threads = 2;
  const LostFramesResult r = experiment(o).run();
  ASSERT_EQ(r.shares.size(), 1u);
  const LostFramesShareResult& s = r.shares[0];
  EXPECT_LE(s.floor.rmse_deleted_m, s.vigil.rmse_deleted_m);
  EXPECT_GE(s.floor.within_share, s.vigil.within_share);
  EXPECT_LE(s.floor.rmse_deleted_m, s.baseline.rmse_deleted_m);
  EXPECT_GE(s.floor.within_share, s.baseline.within_share);
}

TEST(LostFrames, NoisyFloorLearnsAKicksVelocityFromTheNoiseOfItsSightings) {
  // The known capture with one noisy sighting: the first after the kick
  // before frame 20 is 3 mm off in y, and the five frames after it are
  // lost. The kick's instant is frame 19's (the ball rested until then).
  KnownCapture c = known_capture();
  const Eigen::Vector2d noise(0.0, 0.003);
  // inputs[0] is the geometry, inputs[1 + k] frame k.
  c.inputs.inputs[1 + 20].frame->balls[0].p_F_m += noise;
  const LostFramesExperiment e(c.inputs, c.truth, TrackerOptions{});
  std::vector<std::size_t> deleted = {21, 22, 23, 24, 25};
  std::vector<LostFramesSeriesRow> series;
  const LostFramesRun run = e.run_deleted(deleted, &series);
  for (std::size_t k = 1; k < 120; ++k) {
    const LostFramesSeriesRow& r = series[k];
    ASSERT_TRUE(r.floor_noisy_has) << k;
    const Eigen::Vector2d error = r.floor_noisy_m - r.truth_m;
    if (k < 20) {
      EXPECT_EQ(error.norm(), 0.0) << k;  // noise-free sightings: the truth
    } else if (k <= 25) {
      // One sighting at tau = dt: dv = noise / dt, the error dv * tau,
      // growing by the noise every frame.
      EXPECT_NEAR(error.x(), 0.0, 1e-12) << k;
      EXPECT_NEAR(error.y(), 0.003 * static_cast<double>(k - 19), 1e-9) << k;
      EXPECT_EQ((r.floor_m - r.truth_m).norm(), 0.0) << k;  // the floor knows the kick from the sighting
    } else if (k == 26) {
      // A second, exact sighting at tau = 7 dt: dv = noise dt / (dt^2 + 49 dt^2).
      EXPECT_NEAR(error.y(), 0.003 * 7.0 / 50.0, 1e-9) << k;
    } else if (k >= 34 && k <= 80) {
      // The touch before frame 34 starts afresh from exact sightings.
      EXPECT_NEAR(error.norm(), 0.0, 1e-12) << k;
    }
  }
  EXPECT_GT(run.floor_noisy.all.rmse, run.floor.all.rmse);
  // A detection further than the gate from the truth is another ball's:
  // no sighting, no noise.
  KnownCapture far = known_capture();
  BallDetection other;
  other.p_F_m = far.truth.balls[20].p_m.head<2>() + Eigen::Vector2d(0.0, 2 * kNoisyFloorGate_m);
  far.inputs.inputs[1 + 20].frame->balls.push_back(other);
  std::vector<LostFramesSeriesRow> far_series;
  LostFramesExperiment(far.inputs, far.truth, TrackerOptions{}).run_deleted(deleted, &far_series);
  for (std::size_t k = 1; k < 120; ++k)
    EXPECT_EQ((far_series[k].floor_noisy_m - far_series[k].truth_m).norm(), 0.0) << k;
}

TEST(LostFrames, NoisyFloorLiesBetweenTheFloorAndHoldingTheLastPosition) {
  // The simulated passes with the simulator's detection noise: learning a
  // kick's velocity from noisy sightings costs more than knowing it, and
  // less than not following the ball at all. (Only at 0 % is the order
  // against the floor a law: with lost frames the carried velocity error
  // can shorten the floor's continuation, and at 90 % some seeds put the
  // noisy floor below it.)
  LostFramesOptions o;
  o.shares = {0.0, 0.5, 0.9};
  o.runs = 3;
  o.skip_after_placement_s = 1.0;
  o.threads = 2;
  const LostFramesResult r = experiment(o).run();
  ASSERT_EQ(r.shares.size(), 3u);
  EXPECT_GT(r.shares[0].floor_noisy.rmse_all_m, 0.0);
  EXPECT_EQ(r.shares[0].floor.rmse_all_m, 0.0);
  EXPECT_LE(r.shares[0].floor_noisy.within_share, r.shares[0].floor.within_share);
  for (const LostFramesShareResult& s : r.shares) {
    EXPECT_LT(s.floor_noisy.rmse_all_m, s.baseline.rmse_all_m) << s.share;
    EXPECT_LT(s.floor_noisy.rmse_all_m, 2 * s.floor.rmse_all_m + 0.01) << s.share;
  }
}

TEST(LostFrames, RejectsBadOptionsAndForeignTruth) {
  LostFramesOptions o;
  o.shares = {1.5};
  EXPECT_THROW(experiment(o), std::invalid_argument);
  o.shares = {0.5};
  o.runs = 0;
  EXPECT_THROW(experiment(o), std::invalid_argument);
  o.runs = 1;
  o.floor_event_dv_m_s = 0.0;
  EXPECT_THROW(experiment(o), std::invalid_argument);
  o.floor_event_dv_m_s = std::nan("");
  EXPECT_THROW(experiment(o), std::invalid_argument);
  o.floor_event_dv_m_s = 0.5;
  o.floor_wall_margin_m = -0.1;
  EXPECT_THROW(experiment(o), std::invalid_argument);
  o.floor_wall_margin_m = 0.25;
  EXPECT_THROW(experiment(o).run_deleted({capture().truth.balls.size()}), std::invalid_argument);
  GroundTruth other = capture().truth;
  for (BallTruth& b : other.balls) b.t_s += 100.0;
  EXPECT_THROW(LostFramesExperiment(capture().inputs, other, TrackerOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace vigil
