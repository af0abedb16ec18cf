#include "vigil/eval/lost_frames.h"

#include "vigil/sim/ssl_scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace vigil {
namespace {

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

TEST(LostFrames, FramesAreTheTruthInstantsOfTheCapture) {
  const LostFramesExperiment e = experiment();
  // The passes scenario's cameras are synchronised: one truth row per frame,
  // and each of the 4 cameras' packets falls on one of them.
  EXPECT_EQ(e.frames(), capture().truth.balls.size());
  for (std::size_t i = 1; i < e.frames(); ++i) EXPECT_LT(e.frame_time(i - 1), e.frame_time(i));
}

TEST(LostFrames, BothMethodsScoreWithoutLoss) {
  const LostFramesRun r = experiment().run_once(0.0, 1);
  EXPECT_TRUE(r.deleted.empty());
  for (const LostFramesRunScore* s : {&r.vigil, &r.baseline}) {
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
  EXPECT_EQ(r.vigil.frames, n);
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
  }
  EXPECT_EQ(lost_frames_csv(r1), lost_frames_csv(r2));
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
}

TEST(LostFrames, RejectsBadOptionsAndForeignTruth) {
  LostFramesOptions o;
  o.shares = {1.5};
  EXPECT_THROW(experiment(o), std::invalid_argument);
  o.shares = {0.5};
  o.runs = 0;
  EXPECT_THROW(experiment(o), std::invalid_argument);
  GroundTruth other = capture().truth;
  for (BallTruth& b : other.balls) b.t_s += 100.0;
  EXPECT_THROW(LostFramesExperiment(capture().inputs, other, TrackerOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace vigil
