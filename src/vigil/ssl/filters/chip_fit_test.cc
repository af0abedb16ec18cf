#include "vigil/ssl/filters/chip_fit.h"

#include "vigil/ssl/filters/ball_motion.h"
#include "vigil/ssl/filters/ground_projection.h"
#include "vigil/ssl/testing/chip_detect_options.h"
#include "vigil/ssl/testing/vision_scene.h"
#include "vigil/core/units.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

namespace vigil {
namespace {

using testing::kDt60;
using testing::kBallRadius_m;
using testing::kVisionSigma_m;
using testing::kCamA;
using testing::kCamB;

// Where a ball is at tau after t0: a free parabola (chip) or a ball on the
// floor at the radius with a constant acceleration in the plane (roll).
struct Trajectory {
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d v0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d a = Eigen::Vector3d(0.0, 0.0, -kGravity_m_s2);
  Eigen::Vector3d at(double tau) const { return p0 + v0 * tau + 0.5 * a * tau * tau; }
};

Trajectory chip(const Eigen::Vector3d& p0, const Eigen::Vector3d& v0) { return {p0, v0, {0.0, 0.0, -kGravity_m_s2}}; }

Trajectory roll(const Eigen::Vector2d& p0, const Eigen::Vector2d& v0, double decel) {
  const Eigen::Vector2d a = -decel * v0.normalized();
  return {{p0.x(), p0.y(), kBallRadius_m}, {v0.x(), v0.y(), 0.0}, {a.x(), a.y(), 0.0}};
}

// Frames 0 .. frames-1 at 60 Hz from t0, every camera in every frame, in
// frame order (camera order within a frame); noise sigma per axis.
template <typename Path>
std::vector<GroundSighting> sightings(const Path& tr, double t0, int frames, const std::vector<Eigen::Vector3d>& cams,
                                      double sigma, std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<GroundSighting> out;
  for (int f = 0; f < frames; ++f) {
    const double tau = f * kDt60;
    for (const Eigen::Vector3d& c : cams) {
      GroundSighting s;
      s.t_s = t0 + tau;
      s.p_FC_m = c;
      s.g_F_m = ground_projection(tr.at(tau), c, kBallRadius_m);
      if (rng) s.g_F_m += sigma * Eigen::Vector2d(n(*rng), n(*rng));
      out.push_back(s);
    }
  }
  return out;
}

kalman::Vec<6> error_of(const BallisticFit& f, const Trajectory& tr) {
  kalman::Vec<6> e;
  e << f.p0_m - tr.p0, f.v0_m_s - tr.v0;
  return e;
}

double normalised_error(const BallisticFit& f, const Trajectory& tr) {
  const kalman::Vec<6> e = error_of(f, tr);
  return e.dot(f.covariance.ldlt().solve(e));
}

const Trajectory kChip = chip({1.0, 0.5, kBallRadius_m}, {2.0, 1.0, 3.0});
constexpr int kFrames = 13;  // 0 .. 0.2 s at 60 Hz

TEST(ChipFit, NoiseFreeTwoCamerasRecoversTheParabolaExactly) {
  const ChipFitOptions o;
  const double t0 = 12.5;  // an arbitrary clock: only tau matters
  const auto s = sightings(kChip, t0, kFrames, {kCamA, kCamB}, 0.0, nullptr);
  const BallisticFit f = fit_ballistic(s, t0, o);
  ASSERT_TRUE(f.ok);
  EXPECT_EQ(f.n, 2 * kFrames);
  EXPECT_DOUBLE_EQ(f.t0_s, t0);
  EXPECT_LT((f.p0_m - kChip.p0).norm(), 1e-6) << f.p0_m.transpose();
  EXPECT_LT((f.v0_m_s - kChip.v0).norm(), 1e-6) << f.v0_m_s.transpose();
  EXPECT_LT(f.chi2, 1e-6);
  // position_at / velocity_at follow the same parabola.
  EXPECT_LT((f.position_at(t0 + 0.15, kGravity_m_s2) - kChip.at(0.15)).norm(), 1e-6);
  EXPECT_LT((f.velocity_at(t0 + 0.15, kGravity_m_s2) - Eigen::Vector3d(2.0, 1.0, 3.0 - kGravity_m_s2 * 0.15)).norm(), 1e-6);
}

TEST(ChipFit, NoiseFreeOneCameraRecoversTheParabolaExactly) {
  const ChipFitOptions o;
  const auto s = sightings(kChip, 0.0, kFrames, {kCamA}, 0.0, nullptr);
  const BallisticFit f = fit_ballistic(s, 0.0, o);
  ASSERT_TRUE(f.ok);
  EXPECT_LT((f.p0_m - kChip.p0).norm(), 1e-6) << f.p0_m.transpose();
  EXPECT_LT((f.v0_m_s - kChip.v0).norm(), 1e-6) << f.v0_m_s.transpose();
  EXPECT_LT(f.chi2, 1e-6);
}

TEST(ChipFit, NoiseFreeFitStartingMidFlight) {
  // t0 need not be the kick: a window later in the flight, with the ball
  // already high (0.43 m), fitted at its own first sighting. The default
  // prior z0 ~ floor (z0_prior_sigma_m) assumes the window starts at the
  // kick, so it is switched off here.
  ChipFitOptions o;
  o.z0_prior_sigma_m = 0.0;
  const Trajectory later = chip(kChip.at(0.2), Eigen::Vector3d(2.0, 1.0, 3.0 - kGravity_m_s2 * 0.2));
  const auto s = sightings(later, 0.2, kFrames, {kCamA, kCamB}, 0.0, nullptr);
  const BallisticFit f = fit_ballistic(s, 0.2, o);
  ASSERT_TRUE(f.ok);
  EXPECT_LT((f.p0_m - later.p0).norm(), 1e-6);
  EXPECT_LT((f.v0_m_s - later.v0).norm(), 1e-6);
}

// Noisy fits: the error normalised by the fit's own covariance is
// chi-squared with 6 dof, and the residual chi2 with 2n - 6.
void check_noisy_fit_consistency(const std::vector<Eigen::Vector3d>& cams, const char* label, double nees_bound) {
  const ChipFitOptions o;  // sigma 3 mm, as simulated
  constexpr int kSeeds = 50;
  const int n = kFrames * static_cast<int>(cams.size());
  const int dof = 2 * n - 6;
  double sum_nees = 0.0, sum_chi2 = 0.0, max_nees = 0.0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    std::mt19937 rng(1000 + seed);
    const auto s = sightings(kChip, 0.0, kFrames, cams, kVisionSigma_m, &rng);
    const BallisticFit f = fit_ballistic(s, 0.0, o);
    ASSERT_TRUE(f.ok) << "seed " << seed;
    ASSERT_EQ(f.n, n);
    // Each component within a few of its own standard deviations.
    const kalman::Vec<6> e = error_of(f, kChip);
    for (int i = 0; i < 6; ++i) {
      EXPECT_LT(std::abs(e(i)), 5.0 * std::sqrt(f.covariance(i, i)))
          << label << " seed " << seed << " component " << i << " error " << e(i);
    }
    const double nees = normalised_error(f, kChip);
    EXPECT_LT(nees, nees_bound) << label << " seed " << seed;
    // Per-fit residual chi2 within 5 standard deviations of its mean.
    EXPECT_NEAR(f.chi2, dof, 5.0 * std::sqrt(2.0 * dof)) << label << " seed " << seed;
    sum_nees += nees;
    sum_chi2 += f.chi2;
    max_nees = std::max(max_nees, nees);
  }
  const double mean_nees = sum_nees / kSeeds, mean_chi2 = sum_chi2 / kSeeds;
  std::printf("[%s] mean NEES %.2f (expect 6), max %.2f; mean chi2 %.2f (expect %d)\n", label, mean_nees, max_nees,
              mean_chi2, dof);
  // Means over 50 fits: 3.5 standard errors (sd 0.49 and sqrt(2 dof / 50)).
  EXPECT_NEAR(mean_nees, 6.0, 3.5 * std::sqrt(12.0 / kSeeds)) << label;
  EXPECT_NEAR(mean_chi2, dof, 3.5 * std::sqrt(2.0 * dof / kSeeds)) << label;
}

TEST(ChipFit, NoisyTwoCameraFitIsConsistentWithItsCovariance) {
  // chi2(6): P(> 30) ~ 4e-5 per fit.
  check_noisy_fit_consistency({kCamA, kCamB}, "two cameras", 30.0);
}

TEST(ChipFit, NoisyOneCameraFitIsConsistentWithItsCovariance) {
  // One camera sees the height only through the curvature of the track, so
  // the 0.2 s fit is far less linear: without the z0 prior one seed of 50
  // reached NEES 30.1 with Gauss-Newton fully converged. With the default
  // prior (z0_prior_sigma_m = 0.1, true here) the max is 11.6, mean 4.7
  // (below 6: the prior is exact for this kick). The per-fit bound is looser.
  check_noisy_fit_consistency({kCamA}, "one camera", 45.0);
}

TEST(ChipFit, TwoCamerasMeasureHeightBetterThanOne) {
  const ChipFitOptions o;
  const auto s1 = sightings(kChip, 0.0, kFrames, {kCamA}, 0.0, nullptr);
  const auto s2 = sightings(kChip, 0.0, kFrames, {kCamA, kCamB}, 0.0, nullptr);
  const BallisticFit f1 = fit_ballistic(s1, 0.0, o), f2 = fit_ballistic(s2, 0.0, o);
  ASSERT_TRUE(f1.ok && f2.ok);
  // Twice the sightings alone would give half the variance; the second
  // viewpoint gives much more than that on vz.
  EXPECT_LT(f2.covariance(5, 5), 0.5 * f1.covariance(5, 5));
  EXPECT_LT(f2.covariance(2, 2), 0.5 * f1.covariance(2, 2));
}

TEST(ChipFit, TooFewSightingsIsNotOk) {
  const ChipFitOptions o;
  const auto s = sightings(kChip, 0.0, 1, {kCamA, kCamB}, 0.0, nullptr);  // two sightings
  EXPECT_FALSE(fit_ballistic(s, 0.0, o).ok);
  EXPECT_FALSE(fit_flat(s, 0.0, o).ok);
}

TEST(ChipFit, FlatFitIsExactForARollingBall) {
  const ChipFitOptions o;
  const Trajectory r = roll({-1.0, 0.3}, {3.0, -1.0}, 0.5);
  const auto s = sightings(r, 2.0, kFrames, {kCamA, kCamB}, 0.0, nullptr);
  const FlatFit f = fit_flat(s, 2.0, o);
  ASSERT_TRUE(f.ok);
  EXPECT_LT((f.p0_m - r.p0.head<2>()).norm(), 1e-9);
  EXPECT_LT((f.v0_m_s - r.v0.head<2>()).norm(), 1e-9);
  EXPECT_LT((f.a_m_s2 - r.a.head<2>()).norm(), 1e-7);
  EXPECT_LT(f.chi2, 1e-9);
}

TEST(ChipFitProperty, BallisticFitIsInvariantToSightingOrder) {
  const ChipFitOptions o;
  const ChipDetectOptions d;
  for (int seed = 0; seed < 20; ++seed) {
    std::mt19937 rng(77 + seed);
    auto s = sightings(kChip, 1.0, kFrames, {kCamA, kCamB}, kVisionSigma_m, &rng);
    const BallisticFit ref = fit_ballistic(s, 1.0, o);
    const ChipDecision ref_d = detect_chip(s, o, d);
    ASSERT_TRUE(ref.ok);
    for (int k = 0; k < 5; ++k) {
      std::shuffle(s.begin(), s.end(), rng);
      const BallisticFit f = fit_ballistic(s, 1.0, o);
      ASSERT_TRUE(f.ok);
      EXPECT_LT((f.p0_m - ref.p0_m).norm(), 1e-9) << "seed " << seed;
      EXPECT_LT((f.v0_m_s - ref.v0_m_s).norm(), 1e-9) << "seed " << seed;
      EXPECT_NEAR(f.chi2, ref.chi2, 1e-9 * (1.0 + ref.chi2)) << "seed " << seed;
      EXPECT_LE((f.covariance - ref.covariance).cwiseAbs().maxCoeff(),
                1e-9 * ref.covariance.cwiseAbs().maxCoeff())
          << "seed " << seed;
      // detect_chip takes t0 from the earliest sighting, not the first one.
      const ChipDecision dd = detect_chip(s, o, d);
      EXPECT_EQ(dd.chip, ref_d.chip) << "seed " << seed;
      EXPECT_DOUBLE_EQ(dd.ballistic.t0_s, 1.0);
      EXPECT_LT((dd.ballistic.v0_m_s - ref_d.ballistic.v0_m_s).norm(), 1e-9);
    }
  }
}

// --- detection ---------------------------------------------------------------

// The first frame count (1 .. max_frames) after which the sightings so far
// are declared a chip; 0 if never.
// rolling: the floor hypothesis detect_chip tests against (nullptr: the
// constant-acceleration fit_flat; the tracker passes its rolling model).
template <typename Path>
int first_detection_frame(const Path& tr, const std::vector<Eigen::Vector3d>& cams, int max_frames, std::mt19937& rng,
                          const BallModelStraightTwoPhase* rolling = nullptr) {
  const ChipFitOptions o;
  const ChipDetectOptions d;
  const auto all = sightings(tr, 0.0, max_frames, cams, kVisionSigma_m, &rng);
  for (int f = 1; f <= max_frames; ++f) {
    const std::span<const GroundSighting> prefix(all.data(), f * cams.size());
    if (detect_chip(prefix, o, d, rolling).chip) return f;
  }
  return 0;
}

// A ball on the floor under the tracker's two-phase model, kicked with v0
// kick_age_s before the window (0: at its first frame).
struct TwoPhaseRoll {
  Eigen::Vector2d p0, v0;
  BallModelStraightTwoPhase model;
  double kick_age_s = 0.0;
  Eigen::Vector3d at(double tau) const {
    const BallMotion m = advance_ball(p0, v0, kick_age_s + tau, model, v0.norm());
    return {m.p_m.x(), m.p_m.y(), kBallRadius_m};
  }
};

// A random chip: vz in [2, 4] m/s, 0.5 .. 4 m/s horizontally in any
// direction, kicked from anywhere in the two cameras' overlap.
Trajectory random_chip(std::mt19937& rng) {
  std::uniform_real_distribution<double> vz(2.0, 4.0), vh(0.5, 4.0), dir(-std::numbers::pi, std::numbers::pi),
      x(-2.0, 2.0), y(-1.5, 1.5);
  const double h = vh(rng), a = dir(rng);
  const double px = x(rng), py = y(rng);
  return chip({px, py, kBallRadius_m}, {h * std::cos(a), h * std::sin(a), vz(rng)});
}

Trajectory random_roll(std::mt19937& rng) {
  // Rolling (0.3 .. 0.6 m/s^2) or still sliding (up to 4 m/s^2), never
  // stopping within the window.
  std::uniform_real_distribution<double> speed(1.0, 6.0), dir(-std::numbers::pi, std::numbers::pi), x(-3.0, 3.0),
      y(-2.0, 2.0), decel(0.3, 4.0);
  const double dec = decel(rng);
  const double s = speed(rng) + dec * 0.7, a = dir(rng);
  const double px = x(rng), py = y(rng);
  return roll({px, py}, {s * std::cos(a), s * std::sin(a)}, dec);
}

TEST(ChipFit, RollingBallIsNeverDetectedAsAChip) {
  constexpr int kSeeds = 50;
  const BallModelStraightTwoPhase model;
  for (const BallModelStraightTwoPhase* rolling : {static_cast<const BallModelStraightTwoPhase*>(nullptr), &model}) {
    int false_two = 0, false_one = 0;
    for (int seed = 0; seed < kSeeds; ++seed) {
      std::mt19937 rng(5000 + seed);
      const Trajectory r = random_roll(rng);
      // Every prefix up to 40 frames (0.65 s), as long as one camera may
      // need to see a chip (below).
      if (first_detection_frame(r, {kCamA, kCamB}, 40, rng, rolling) != 0) ++false_two;
      if (first_detection_frame(r, {kCamA}, 40, rng, rolling) != 0) ++false_one;
      if (first_detection_frame(r, {kCamB}, 40, rng, rolling) != 0) ++false_one;
    }
    std::printf("[constant-deceleration roll, %s hypothesis] false chips: two cameras %d/%d, one camera %d/%d\n",
                rolling ? "rolling-model" : "flat", false_two, kSeeds, false_one, 2 * kSeeds);
    if (!rolling) {  // fit_flat explains a constant deceleration exactly
      EXPECT_EQ(false_two, 0);
      EXPECT_EQ(false_one, 0);
    }
  }
}

// A ball on the floor under the tracker's own model (slide at -3, roll at
// -0.26 m/s^2), kicked kick_age_s before the window starts.
int two_phase_false_chips(unsigned seed0, bool two_cameras, bool kicked_earlier,
                          const BallModelStraightTwoPhase* rolling) {
  const BallModelStraightTwoPhase model;
  std::uniform_real_distribution<double> speed(1.0, 6.5), dir(-std::numbers::pi, std::numbers::pi), x(-3.0, 3.0),
      y(-2.0, 2.0), age(0.0, 1.5);
  int false_chips = 0;
  for (int seed = 0; seed < 50; ++seed) {
    std::mt19937 rng(seed0 + seed);
    const double s = speed(rng), a = dir(rng);
    const double px = x(rng), py = y(rng);
    const double kick_age = kicked_earlier ? age(rng) : 0.0;
    const TwoPhaseRoll r{{px, py}, {s * std::cos(a), s * std::sin(a)}, model, kick_age};
    const std::vector<Eigen::Vector3d> cams =
        two_cameras ? std::vector<Eigen::Vector3d>{kCamA, kCamB} : std::vector<Eigen::Vector3d>{seed % 2 ? kCamA : kCamB};
    if (first_detection_frame(r, cams, 40, rng, rolling) != 0) ++false_chips;
  }
  std::printf("[two-phase roll, %s, kicked %s, %s hypothesis] false chips %d/50\n",
              two_cameras ? "two cameras" : "one camera", kicked_earlier ? "earlier" : "at t0",
              rolling ? "rolling-model" : "flat", false_chips);
  return false_chips;
}

TEST(ChipFit, TwoPhaseRollingBallIsNeverDetectedAsAChip) {
  const BallModelStraightTwoPhase model;
  EXPECT_EQ(two_phase_false_chips(7000, true, false, nullptr), 0);
  EXPECT_EQ(two_phase_false_chips(7100, false, false, nullptr), 0);
  EXPECT_EQ(two_phase_false_chips(7200, false, true, nullptr), 0);
  EXPECT_EQ(two_phase_false_chips(7300, true, false, &model), 0);
  EXPECT_EQ(two_phase_false_chips(7400, false, false, &model), 0);
  EXPECT_EQ(two_phase_false_chips(7500, true, true, &model), 0);
}

// Found by this test and fixed (fit_rolling now tries both phases, sliding
// and already rolling):
// fit_rolling assumes the ball was kicked at t0 (s_kick = |v0| at the
// window's start), so a ball that is already rolling is modelled as still
// sliding at -3 m/s^2. The floor hypothesis then misses by ~0.5 * 2.7 * tau^2
// and the parabola wins. Failing case (seed 7002 below): a ball kicked at
// 5.09 m/s, velocity (-5.03, -0.79), 1.257 s before the window, so rolling
// at 3.09 m/s at t0 (below 0.64 x 5.09 = 3.26), from (-1.59, 1.94), seen by
// the camera at (-3, 2.25, 4), is declared a chip after 12 frames: vz0 =
// 6.75 m/s (sigma 0.33), p0z = 0.013 m, chi2 ballistic 18.7 (19 dof) vs
// rolling 50.9 (gain 32.2 >= 25). Expected: not a chip (fit_flat,
// rolling == nullptr, gets 0/50 on the same kind of data). Measured: 1
// false chip in 50 one-camera balls.
TEST(ChipFit, AlreadyRollingBallIsNotAChipWithTheRollingModel) {
  const BallModelStraightTwoPhase model;
  EXPECT_EQ(two_phase_false_chips(7000, false, true, &model), 0);
}

TEST(ChipFit, RollingBallStraightTowardsACameraIsNotAChip) {
  // The hardest geometry for one camera: motion along the ray's ground
  // track, where a chip also only stretches the track.
  const BallModelStraightTwoPhase model;
  for (const BallModelStraightTwoPhase* rolling : {static_cast<const BallModelStraightTwoPhase*>(nullptr), &model}) {
    int detections = 0;
    for (int seed = 0; seed < 50; ++seed) {
      std::mt19937 rng(9000 + seed);
      const Eigen::Vector2d p0(0.0, 0.0);
      const Eigen::Vector2d v = 3.0 * (kCamA.head<2>() - p0).normalized() * (seed % 2 ? 1.0 : -1.0);
      if (first_detection_frame(TwoPhaseRoll{p0, v, model, 0.0}, {kCamA}, 40, rng, rolling) != 0) ++detections;
    }
    EXPECT_EQ(detections, 0) << (rolling ? "rolling-model" : "flat");
  }
}

// Frames (from the kick, at 60 Hz) while the chip is still in its first
// flight: the sightings generator has no bounce.
int frames_in_flight(const Trajectory& c) { return static_cast<int>(std::floor(2.0 * c.v0.z() / kGravity_m_s2 / kDt60)) + 1; }

struct DetectionRate {
  int seeds = 0, within = 0, in_flight = 0, sum_frames = 0;
  double mean_frame() const { return in_flight ? static_cast<double>(sum_frames) / in_flight : 0.0; }
};

// Random chips (vz >= 2 m/s): how many are detected within `frames`, and
// how many at all before their first bounce.
DetectionRate chip_detection_rate(int seeds, unsigned seed0, bool two_cameras, int frames,
                                  const BallModelStraightTwoPhase* rolling) {
  DetectionRate r;
  r.seeds = seeds;
  for (int seed = 0; seed < seeds; ++seed) {
    std::mt19937 rng(seed0 + seed);
    const Trajectory c = random_chip(rng);
    const std::vector<Eigen::Vector3d> cams =
        two_cameras ? std::vector<Eigen::Vector3d>{kCamA, kCamB} : std::vector<Eigen::Vector3d>{seed % 2 ? kCamA : kCamB};
    const int f = first_detection_frame(c, cams, frames_in_flight(c), rng, rolling);
    if (f > 0) {
      ++r.in_flight;
      r.sum_frames += f;
      if (f <= frames) ++r.within;
    }
  }
  std::printf("[random chips, %s, %s hypothesis] %d/%d within %d frames, %d/%d before the first bounce (mean first "
              "frame %.2f)\n",
              two_cameras ? "two cameras" : "one camera", rolling ? "rolling-model" : "flat", r.within, seeds, frames,
              r.in_flight, seeds, r.mean_frame());
  return r;
}

TEST(ChipFit, TheExampleChipIsDetectedWithinTenFramesOfTwoCameras) {
  constexpr int kSeeds = 50;
  const BallModelStraightTwoPhase model;
  for (const BallModelStraightTwoPhase* rolling : {static_cast<const BallModelStraightTwoPhase*>(nullptr), &model}) {
    int detected = 0;
    for (int seed = 0; seed < kSeeds; ++seed) {
      std::mt19937 rng(200 + seed);
      if (first_detection_frame(kChip, {kCamA, kCamB}, 10, rng, rolling) > 0) ++detected;
    }
    std::printf("[example chip, two cameras, %s hypothesis] detected %d/%d within 10 frames\n",
                rolling ? "rolling-model" : "flat", detected, kSeeds);
    EXPECT_GE(detected, kSeeds * 95 / 100);
  }
}

TEST(ChipFit, RandomChipsAreDetectedWithinTenFramesOfTwoCameras) {
  const BallModelStraightTwoPhase model;
  EXPECT_GE(chip_detection_rate(200, 3000, true, 10, nullptr).within, 190);
  EXPECT_GE(chip_detection_rate(200, 3000, true, 10, &model).within, 190);
}

TEST(ChipFit, RandomChipsSeenByOneCameraAreDetected) {
  // One camera is much weaker than two: its track of a chip is, for the
  // first ~15 frames, almost a constant-acceleration curve, which fit_flat
  // absorbs (rolling == nullptr). Even without noise, the example chip's
  // chi2(flat) - chi2(ballistic) after 15 frames is 0.13 (camera A) and 8
  // (camera B), against min_chi2_gain = 25: no noise draw makes "within 15
  // frames" hold for the flat hypothesis. The tracker's rolling model is the
  // stricter hypothesis it passes.
  const BallModelStraightTwoPhase model;
  const DetectionRate flat = chip_detection_rate(200, 4000, false, 15, nullptr);
  const DetectionRate rolled = chip_detection_rate(200, 4000, false, 15, &model);
  EXPECT_GE(flat.in_flight, 170);    // before the bounce, with the flat hypothesis
  // Measured: flat 2/200 within 15 frames, 183/200 before the bounce
  // (mean first frame 21.4); rolling model 172/200 (86 %) within 15 frames,
  // 200/200 before the bounce (mean 12.2).
  EXPECT_GE(rolled.within, 160);     // within 15 frames, with the rolling model
  EXPECT_GE(rolled.in_flight, 196);
}

TEST(DetectChipMemo, GivesTheSameDecisionAsDetectChipAndRemembersOnlyEqualArguments) {
  const ChipFitOptions o;
  const ChipDetectOptions d;
  const BallModelStraightTwoPhase model;
  std::mt19937 rng(5);
  const auto s = sightings(kChip, 1.0, kFrames, {kCamA, kCamB}, kVisionSigma_m, &rng);
  DetectChipMemo memo;
  auto expect_same = [](const ChipDecision& a, const ChipDecision& b) {
    EXPECT_EQ(a.chip, b.chip);
    EXPECT_EQ(a.ballistic.ok, b.ballistic.ok);
    EXPECT_EQ(a.ballistic.p0_m, b.ballistic.p0_m);
    EXPECT_EQ(a.ballistic.v0_m_s, b.ballistic.v0_m_s);
    EXPECT_EQ(a.ballistic.chi2, b.ballistic.chi2);
    EXPECT_EQ(a.flat.chi2, b.flat.chi2);
  };
  const ChipDecision direct = detect_chip(s, o, d, &model);
  ASSERT_TRUE(direct.chip) << "the example chip, seen long enough";
  expect_same(memo(s, o, d, &model), direct);
  expect_same(memo(s, o, d, &model), direct);
  EXPECT_EQ(memo.calls(), 2u);
  EXPECT_EQ(memo.hits(), 1u);
  // Any argument that differs is a new call: fewer sightings, one sighting
  // moved, other options, another or no rolling model.
  const std::span<const GroundSighting> fewer(s.data(), s.size() - 1);
  expect_same(memo(fewer, o, d, &model), detect_chip(fewer, o, d, &model));
  auto moved = s;
  moved[3].g_F_m.x() += 1e-6;
  expect_same(memo(moved, o, d, &model), detect_chip(moved, o, d, &model));
  ChipDetectOptions strict = d;
  strict.min_chi2_gain = 1e6;
  const ChipDecision refused = memo(s, o, strict, &model);
  EXPECT_FALSE(refused.chip);
  BallModelStraightTwoPhase other = model;
  other.acc_roll_m_s2 -= 0.1;
  expect_same(memo(s, o, d, &other), detect_chip(s, o, d, &other));
  expect_same(memo(s, o, d, nullptr), detect_chip(s, o, d, nullptr));
  EXPECT_EQ(memo.hits(), 1u);
  // It keeps the last four: the first call's arguments have been pushed out.
  expect_same(memo(s, o, d, &model), direct);
  EXPECT_EQ(memo.hits(), 1u);
  expect_same(memo(s, o, d, nullptr), detect_chip(s, o, d, nullptr));
  EXPECT_EQ(memo.hits(), 2u);
}

TEST(ChipFit, FewerThanMinSightingsNeverDetects) {
  const ChipFitOptions o;
  ChipDetectOptions d;
  // A high chip seen by two cameras at 30 Hz (every other frame), so that
  // seven sightings span 0.1 s: with the count rule relaxed they are
  // plainly a chip.
  const Trajectory c = chip({1.0, 0.5, kBallRadius_m}, {1.0, 0.5, 5.0});
  int detected_when_allowed = 0;
  for (int seed = 0; seed < 50; ++seed) {
    std::mt19937 rng(600 + seed);
    const auto all = sightings(c, 0.0, 8, {kCamA, kCamB}, kVisionSigma_m, &rng);
    std::vector<GroundSighting> at30;
    for (std::size_t i = 0; i < all.size(); ++i) {
      if ((i / 2) % 2 == 0) at30.push_back(all[i]);
    }
    for (int n = 0; n < d.min_sightings; ++n) {
      const std::span<const GroundSighting> prefix(at30.data(), n);
      const ChipDecision dec = detect_chip(prefix, o, d);
      EXPECT_FALSE(dec.chip) << "seed " << seed << " n " << n;
      EXPECT_FALSE(dec.ballistic.ok) << "no fit below min_sightings";
    }
    const std::span<const GroundSighting> s7(at30.data(), d.min_sightings - 1);
    ASSERT_NEAR(s7.back().t_s - s7.front().t_s, 0.1, 1e-12);
    ChipDetectOptions relaxed = d;
    relaxed.min_sightings = d.min_sightings - 1;
    if (detect_chip(s7, o, relaxed).chip) ++detected_when_allowed;
  }
  // The count rule is what rejects them, not the data.
  std::printf("[min_sightings] 7 sightings detected with min_sightings=7: %d/50\n", detected_when_allowed);
  EXPECT_GE(detected_when_allowed, 25);
}

TEST(ChipFit, TooShortASpanNeverDetects) {
  const ChipFitOptions o;
  ChipDetectOptions d;
  // Eight sightings, all within 0.04 s (< min_span_s), from four cameras.
  const std::vector<Eigen::Vector3d> cams = {kCamA, kCamB, {3.0, -2.25, 4.0}, {-3.0, -2.25, 4.0}};
  const Trajectory c = chip({1.0, 0.5, kBallRadius_m}, {1.0, 0.5, 5.0});
  for (int seed = 0; seed < 10; ++seed) {
    std::mt19937 rng(700 + seed);
    const auto s = sightings(c, 0.0, 3, cams, kVisionSigma_m, &rng);  // 12 sightings, 0.033 s
    ASSERT_GE(static_cast<int>(s.size()), d.min_sightings);
    EXPECT_FALSE(detect_chip(s, o, d).chip);
  }
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// How grSim's ball really decelerates (slide -10 m/s^2, roll -0.7 m/s^2,
// rolling from 0.7 of the kick speed), whatever its geometry publishes.
BallModelStraightTwoPhase grsim_ball() {
  BallModelStraightTwoPhase m;
  m.acc_slide_m_s2 = -10.0;
  m.acc_roll_m_s2 = -0.7;
  m.k_switch = 0.7;
  return m;
}

// The slide deceleration is learned from kicks on the floor: sightings of a
// two-phase ball kicked at t0 with acc_slide -10 (grSim's real value; the
// model handed in says -14) give back about -10.
TEST(ChipFit, SlideDecelerationOfAKickIsRecovered) {
  const BallModelStraightTwoPhase truth = grsim_ball();
  BallModelStraightTwoPhase published = truth;
  published.acc_slide_m_s2 = -14.0;
  ChipFitOptions o;
  double sum = 0.0;
  int n = 0;
  for (unsigned seed = 0; seed < 20; ++seed) {
    std::mt19937 rng(9100 + seed);
    std::uniform_real_distribution<double> speed(2.5, 6.0), dir(-3.14, 3.14);
    const double s = speed(rng), a = dir(rng);
    const TwoPhaseRoll r{{0.5, 0.3}, {s * std::cos(a), s * std::sin(a)}, truth, 0.0};
    const std::vector<GroundSighting> g = sightings(r, 1.0, 12, {kCamA, kCamB}, 0.003, &rng);
    const SlideFit f = fit_slide_acceleration(g, 1.0, published, o);
    const double acc = f.acc_slide_m_s2, chi2 = f.fit.chi2;
    EXPECT_LT(chi2, 2.0 * (2.0 * g.size() - 5.0)) << "seed " << seed;
    sum += acc;
    ++n;
  }
  EXPECT_NEAR(sum / n, -10.0, 1.0);
  // Noise-free: exact to the search's resolution.
  const TwoPhaseRoll r{{0.5, 0.3}, {4.0, 1.0}, truth, 0.0};
  const SlideFit f = fit_slide_acceleration(sightings(r, 1.0, 12, {kCamA, kCamB}, 0.0, nullptr), 1.0, published, o);
  const double acc = f.acc_slide_m_s2, chi2 = f.fit.chi2;
  EXPECT_NEAR(acc, -10.0, 0.1);
  EXPECT_LT(chi2, 1e-2);
}

// How well a kick determines its slide deceleration (SlideFit::sigma_m_s2):
// a kick at 5 m/s slides 150 ms of the 24 frames seen, and its chi2 rises
// steeply off the minimum; one at 1.6 m/s slides 48 ms (three frames) and
// leaves the chi2 nearly flat. The sigma says so (one camera, 3 mm: at most
// 0.44 m/s^2 for the long slides, at least 1.30 for the short ones), and it
// is honest: the long slides' values scatter by about their sigma (0.34).
TEST(ChipFit, SlideSigmaIsSmallForALongSlideAndLargeForAShortOne) {
  const BallModelStraightTwoPhase truth = grsim_ball();
  BallModelStraightTwoPhase published = truth;
  published.acc_slide_m_s2 = -14.0;
  const ChipFitOptions o;
  auto slide_fit = [&](double speed, unsigned seed) {
    std::mt19937 rng(seed);
    const TwoPhaseRoll r{{0.5, 0.3}, {0.8 * speed, 0.6 * speed}, truth, 0.0};
    return fit_slide_acceleration(sightings(r, 1.0, 24, {kCamA}, kVisionSigma_m, &rng), 1.0, published, o);
  };
  double largest_long = 0.0, smallest_short = std::numeric_limits<double>::infinity(), sum2 = 0.0;
  const int n = 20;
  for (unsigned seed = 0; seed < n; ++seed) {
    const SlideFit fast = slide_fit(5.0, 700 + seed), slow = slide_fit(1.6, 800 + seed);
    largest_long = std::max(largest_long, fast.sigma_m_s2);
    smallest_short = std::min(smallest_short, slow.sigma_m_s2);
    sum2 += std::pow(fast.acc_slide_m_s2 - truth.acc_slide_m_s2, 2);
  }
  const double scatter = std::sqrt(sum2 / n);
  std::printf("[slide sigma] 5 m/s: largest %.2f m/s^2 (values scatter by %.2f); 1.6 m/s: smallest %.2f m/s^2\n",
              largest_long, scatter, smallest_short);
  EXPECT_LT(largest_long, 1.0);
  EXPECT_GT(smallest_short, 2.5 * largest_long);
  EXPECT_LT(scatter, 2.0 * largest_long);
}

// grSim kicks just after a frame: the ball has slid a whole frame when it is
// first seen. A fit that starts the slide at the first sighting needs a
// harder slide to reach the rolling speed (k_switch of the kick speed) on
// time; started at the kick instant found from where the ball was last
// seen, it finds grSim's -10 m/s^2, for a kick at any instant in the frame.
TEST(ChipFit, SlideFitFromTheKickInstantFindsTheTrueSlide) {
  const BallModelStraightTwoPhase truth = grsim_ball();
  BallModelStraightTwoPhase published = truth;
  published.acc_slide_m_s2 = -14.0;
  const ChipFitOptions o;
  const Eigen::Vector2d p_kick(0.5, 0.3);
  const double t_first = 1.0, t_before = t_first - kDt60;
  for (const double age_frames : {0.0, 0.5, 1.0}) {
    const TwoPhaseRoll r{p_kick, {4.0, 1.0}, truth, age_frames * kDt60};
    const std::vector<GroundSighting> g = sightings(r, t_first, 24, {kCamA, kCamB}, 0.0, nullptr);
    const SlideFit from_first = fit_slide_acceleration(g, t_first, published, o);
    const SlideFit from_kick = fit_slide_from_kick(g, p_kick, t_before, t_first, published, o);
    std::printf("[slide from the kick] kicked %.1f frames before the first sighting: %.2f m/s^2 from it, %.2f from "
                "the kick instant (%.1f frames before)\n",
                age_frames, from_first.acc_slide_m_s2, from_kick.acc_slide_m_s2,
                (t_first - from_kick.fit.t0_s) / kDt60);
    EXPECT_NEAR(from_kick.acc_slide_m_s2, -10.0, 0.2) << age_frames << " frames";
    EXPECT_NEAR(t_first - from_kick.fit.t0_s, age_frames * kDt60, 0.05 * kDt60) << age_frames << " frames";
    if (age_frames == 1.0) {
      EXPECT_LT(from_first.acc_slide_m_s2, -12.0);  // the bias the kick instant removes
    }
  }
  // With noise, over random kicks a frame before their first sighting.
  double sum = 0.0;
  const int n = 20;
  for (unsigned seed = 0; seed < n; ++seed) {
    std::mt19937 rng(9300 + seed);
    std::uniform_real_distribution<double> speed(2.5, 6.0), dir(-3.14, 3.14);
    const double s = speed(rng), a = dir(rng);
    const TwoPhaseRoll r{p_kick, {s * std::cos(a), s * std::sin(a)}, truth, kDt60};
    const std::vector<GroundSighting> g = sightings(r, t_first, 24, {kCamA, kCamB}, kVisionSigma_m, &rng);
    const Eigen::Vector2d seen_before = p_kick + Eigen::Vector2d(kVisionSigma_m * 0.5, -kVisionSigma_m * 0.5);
    sum += fit_slide_from_kick(g, seen_before, t_before, t_first, published, o).acc_slide_m_s2;
  }
  EXPECT_NEAR(sum / n, -10.0, 0.3);
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// A chip kicked from rest at p0 half a frame before the first sighting,
// seen from then on; the launch point is where the ball rested, a frame
// before that first sighting (the kick watch's LaunchPoint).
struct KickedChip {
  Trajectory flight;
  double kick_lead_s = 0.5 * kDt60;
  Eigen::Vector3d at(double tau) const { return flight.at(tau + kick_lead_s); }
  LaunchPoint launch() const { return LaunchPoint{-kDt60, flight.p0.head<2>()}; }
};

// A ball kicked from rest at p0 along the floor, the same half frame
// before the first sighting: it slides as `truth` says, then rolls.
struct KickedRoll {
  Eigen::Vector2d p0, v0;
  BallModelStraightTwoPhase truth;
  double kick_lead_s = 0.5 * kDt60;
  Eigen::Vector3d at(double tau) const {
    const BallMotion m = advance_ball(p0, v0, tau + kick_lead_s, truth, v0.norm());
    return {m.p_m.x(), m.p_m.y(), kBallRadius_m};
  }
  LaunchPoint launch() const { return LaunchPoint{-kDt60, p0}; }
};

// The first frame count after which detect_chip with the launch point
// declares a chip; 0 if never within max_frames.
template <typename Path>
int first_launched_detection(const Path& tr, const std::vector<Eigen::Vector3d>& cams, int max_frames,
                             std::mt19937& rng, const BallModelStraightTwoPhase& model, const ChipDetectOptions& d) {
  ChipFitOptions o;
  o.launch = tr.launch();
  const auto all = sightings(tr, 0.0, max_frames, cams, kVisionSigma_m, &rng);
  for (int f = 1; f <= max_frames; ++f) {
    const std::span<const GroundSighting> prefix(all.data(), f * cams.size());
    if (detect_chip(prefix, o, d, &model).chip) return f;
  }
  return 0;
}

struct LaunchedRate {
  int within = 0, ever = 0;
  double mean = 0.0;
};

// grSim's published floor model (chips_proj's tracker runs with it).
BallModelStraightTwoPhase grsim_model() {
  BallModelStraightTwoPhase m = grsim_ball();
  m.acc_slide_m_s2 = -14.0;
  return m;
}

LaunchedRate launched_chip_rate(int seeds, unsigned seed0, int frames, const ChipDetectOptions& d,
                                const BallModelStraightTwoPhase& model) {
  LaunchedRate r;
  int sum = 0;
  for (int seed = 0; seed < seeds; ++seed) {
    std::mt19937 rng(seed0 + seed);
    const KickedChip c{random_chip(rng)};
    const int f = first_launched_detection(c, {seed % 2 ? kCamA : kCamB}, frames_in_flight(c.flight) - 1, rng, model, d);
    if (f > 0) {
      ++r.ever;
      sum += f;
      if (f <= frames) ++r.within;
    }
  }
  r.mean = r.ever ? static_cast<double>(sum) / r.ever : 0.0;
  return r;
}

// A one-camera chip kicked from a known point is told from a kicked ball on
// the floor by the likelihood ratio earlier than by the rolling hypothesis
// and the 4-sigma launch speed: a ball just kicked slides (it cannot keep
// its speed as a chip's projection nearly does), and the launch speed's
// split between height and the speed along the ray, which one camera pins
// down only slowly, need not be known to decide. With grSim's floor model
// (slide -14 m/s^2) and random chips the first detection comes 1.5 frames
// earlier on average; with a real field's slow slide (-3) it gains less
// (printed, not asserted: the kicked floor is then nearly a rolling ball).
TEST(ChipFit, OneCameraChipFromAKnownLaunchIsRecognisedEarlier) {
  for (const bool grsim : {true, false}) {
    const BallModelStraightTwoPhase model = grsim ? grsim_model() : BallModelStraightTwoPhase{};
    const LaunchedRate now = launched_chip_rate(200, 12000, 9, ChipDetectOptions{}, model);
    const LaunchedRate before = launched_chip_rate(200, 12000, 9, testing::options_before_kicked_floor(), model);
    std::printf("[one-camera chips with launch point, slide %.0f m/s^2] kicked floor: %d/200 within 9 frames (mean "
                "first frame %.2f, %d ever); rolling floor, 8 sightings, 4 sigma: %d/200 (mean %.2f, %d ever)\n",
                model.acc_slide_m_s2, now.within, now.mean, now.ever, before.within, before.mean, before.ever);
    if (!grsim) continue;
    // Measured: 100 vs 43 within 9 frames, mean first frame 9.95 vs 11.41.
    EXPECT_GE(now.within, 2 * before.within);
    EXPECT_LT(now.mean, before.mean - 1.0);
    EXPECT_EQ(now.ever, 200);
  }
}

// The other side of the ratio: balls kicked along the floor from the same
// known point, sliding at -10 m/s^2 while the model says -14 (grSim's case:
// the slide is a parameter under a prior), one or two cameras, every
// prefix up to 40 frames: never a chip.
TEST(ChipFit, KickedBallOnTheFloorIsNeverAChip) {
  const BallModelStraightTwoPhase truth = grsim_ball();
  BallModelStraightTwoPhase model = truth;
  model.acc_slide_m_s2 = -14.0;
  std::uniform_real_distribution<double> speed(1.0, 6.5), dir(-std::numbers::pi, std::numbers::pi), x(-3.0, 3.0),
      y(-2.0, 2.0);
  int false_one = 0, false_two = 0;
  for (int seed = 0; seed < 100; ++seed) {
    std::mt19937 rng(13000 + seed);
    const double s = speed(rng), a = dir(rng);
    const KickedRoll r{{x(rng), y(rng)}, {s * std::cos(a), s * std::sin(a)}, truth};
    if (first_launched_detection(r, {seed % 2 ? kCamA : kCamB}, 40, rng, model, ChipDetectOptions{}) != 0) ++false_one;
    if (first_launched_detection(r, {kCamA, kCamB}, 40, rng, model, ChipDetectOptions{}) != 0) ++false_two;
  }
  EXPECT_EQ(false_one, 0);
  EXPECT_EQ(false_two, 0);
}

// fit_kicked_slide fits the slide deceleration under its prior: sightings
// that show it (a fast kick, twelve frames) move it to the truth, and the
// prior's term is part of chi2.
TEST(ChipFit, KickedSlideFitFindsTheSlideUnderItsPrior) {
  const BallModelStraightTwoPhase truth = grsim_ball();
  BallModelStraightTwoPhase model = truth;
  model.acc_slide_m_s2 = -14.0;
  const ChipFitOptions o;
  const TwoPhaseRoll r{{0.5, 0.3}, {4.0, 1.0}, truth, 0.0};
  const auto g = sightings(r, 1.0, 12, {kCamA, kCamB}, 0.0, nullptr);
  const KickedSlideFit f = fit_kicked_slide(g, 1.0, model, o, 5.0);
  EXPECT_NEAR(f.acc_slide_m_s2, -10.0, 0.2);
  const double prior = std::pow((f.acc_slide_m_s2 - -14.0) / 5.0, 2);
  EXPECT_NEAR(f.fit.chi2, prior, 0.2);  // noise-free: the prior's term is (almost) all of it
  // Held at the model's value (a narrow prior) the same kick fits badly.
  EXPECT_GT(fit_kicked_slide(g, 1.0, model, o, 0.01).fit.chi2, 10.0);
}

// A hop that brakes horizontally at a constant rate along its velocity
// (grSim's ball in the air), under gravity.
struct BrakedHop {
  Eigen::Vector3d p0, v0;
  double decel = 0.45;
  Eigen::Vector3d at(double tau) const {
    const Eigen::Vector2d u = v0.head<2>().normalized();
    Eigen::Vector3d p = p0 + v0 * tau;
    p.head<2>() -= 0.5 * decel * tau * tau * u;
    p.z() -= 0.5 * kGravity_m_s2 * tau * tau;
    return p;
  }
  int frames() const { return static_cast<int>(2.0 * v0.z() / kGravity_m_s2 / kDt60); }  // until it lands
};

// A braked hop, fitted with the braking it has, is recovered exactly (and
// position_at / velocity_at follow it); fitted as a free parabola, it
// misses by centimetres by the end of the hop.
TEST(ChipFit, BallisticFitWithTheBrakingRecoversABrakedHopExactly) {
  const BrakedHop hop{{0.5, 0.3, kBallRadius_m}, {3.0, 1.0, 3.0}, 0.45};
  const auto g = sightings(hop, 2.0, hop.frames(), {kCamA}, 0.0, nullptr);
  ChipFitOptions o;
  o.horizontal_decel_m_s2 = 0.45;
  const BallisticFit f = fit_ballistic(g, 2.0, o);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR((f.p0_m - hop.p0).norm(), 0.0, 1e-5);
  EXPECT_NEAR((f.v0_m_s - hop.v0).norm(), 0.0, 1e-4);
  const double tau = hop.frames() * kDt60;
  EXPECT_NEAR((f.position_at(2.0 + tau, kGravity_m_s2) - hop.at(tau)).norm(), 0.0, 1e-4);
  const Eigen::Vector2d v_xy = hop.v0.head<2>() - 0.45 * tau * hop.v0.head<2>().normalized();
  EXPECT_NEAR((f.velocity_at(2.0 + tau, kGravity_m_s2).head<2>() - v_xy).norm(), 0.0, 1e-4);
  const BallisticFit free = fit_ballistic(g, 2.0, ChipFitOptions{});
  ASSERT_TRUE(free.ok);
  EXPECT_GT((free.position_at(2.0 + tau, kGravity_m_s2) - hop.at(tau)).norm(), 0.01);
}

TEST(ChipFit, ProjectedHopFitRecoversTheBrakingExactlyWithoutNoise) {
  const BrakedHop hop{{0.5, 0.3, kBallRadius_m}, {3.0, 1.0, 3.0}, 0.45};
  const auto g = sightings(hop, 2.0, hop.frames(), {kCamA, kCamB}, 0.0, nullptr);
  const HopFit::Result r = fit_projected_hop(g, ChipFitOptions{});
  ASSERT_TRUE(r.ok);
  EXPECT_NEAR(r.decel_m_s2, 0.45, 1e-4);
  EXPECT_EQ(r.cross_accel_m_s2, 0.0);
}

// With 3 mm noise, over random hops seen by one camera or two: the fitted
// braking scatters about the truth as its own sigma says, and two cameras
// determine it better than one.
TEST(ChipFit, ProjectedHopFitIsConsistentWithItsSigma) {
  for (const int cameras : {1, 2}) {
    double z2 = 0.0, z = 0.0, sigma = 0.0;
    int n = 0;
    for (int seed = 0; seed < 60; ++seed) {
      std::mt19937 rng(21000 + seed);
      std::uniform_real_distribution<double> pos(-2.0, 2.0), speed(1.5, 4.0), up(2.0, 3.5), dir(-3.14, 3.14);
      const double s = speed(rng), a = dir(rng);
      const BrakedHop hop{{pos(rng), pos(rng), kBallRadius_m}, {s * std::cos(a), s * std::sin(a), up(rng)}, 0.45};
      const std::vector<Eigen::Vector3d> cams =
          cameras == 2 ? std::vector<Eigen::Vector3d>{kCamA, kCamB} : std::vector<Eigen::Vector3d>{seed % 2 ? kCamA : kCamB};
      const HopFit::Result r = fit_projected_hop(sightings(hop, 0.0, hop.frames(), cams, kVisionSigma_m, &rng), ChipFitOptions{});
      if (!r.ok) continue;
      const double e = (r.decel_m_s2 - 0.45) / std::sqrt(r.variance_m2_s4);
      z += e;
      z2 += e * e;
      sigma += std::sqrt(r.variance_m2_s4);
      ++n;
    }
    std::printf("[projected hops, %d camera(s)] %d/60 fitted, mean z %.2f, rms z %.2f, mean sigma %.3f m/s^2\n",
                cameras, n, z / n, std::sqrt(z2 / n), sigma / n);
    EXPECT_GE(n, 55);
    EXPECT_LT(std::abs(z / n), 0.5);
    EXPECT_GT(std::sqrt(z2 / n), 0.6);
    EXPECT_LT(std::sqrt(z2 / n), 1.5);
    EXPECT_LT(sigma / n, cameras == 2 ? 0.1 : 0.4);
  }
}

TEST(ChipFit, AProjectedHopTooShortOrTooSlowSaysNothing) {
  const BrakedHop hop{{0.5, 0.3, kBallRadius_m}, {3.0, 1.0, 3.0}, 0.45};
  EXPECT_FALSE(fit_projected_hop(sightings(hop, 0.0, 9, {kCamA}, 0.0, nullptr), ChipFitOptions{}).ok);  // 0.13 s
  const BrakedHop up{{0.5, 0.3, kBallRadius_m}, {0.1, 0.0, 3.0}, 0.0};
  EXPECT_FALSE(fit_projected_hop(sightings(up, 0.0, up.frames(), {kCamA}, 0.0, nullptr), ChipFitOptions{}).ok);
}

// One camera sees, for a chip's first frames, mostly a combination of the
// speed along its ray and the upward speed. With a prior on the launch
// elevation (45 +- 15 degrees) the fit of the first six frames after a kick
// from a known point finds the upward speed about twice as well (median
// error) as without, for chips launched anywhere between 30 and 60 degrees
// in any direction. (Not every fit: along the ray a faster, higher launch
// at the same angle projects nearly the same, and the prior does not bound
// the speed. Measured: median 0.71 m/s against 1.40.)
TEST(ChipFit, TheElevationPriorPinsDownAOneCameraChipEarly) {
  std::vector<double> with_error, without_error;
  for (int seed = 0; seed < 100; ++seed) {
    std::mt19937 rng(22000 + seed);
    std::uniform_real_distribution<double> speed(2.5, 5.0), elevation(30.0, 60.0), pos(-2.0, 2.0), dir(-3.14, 3.14);
    const double s = speed(rng), el = elevation(rng) * std::numbers::pi / 180.0;
    const Eigen::Vector2d from(pos(rng), pos(rng));
    const double a = dir(rng);
    const Eigen::Vector2d u(std::cos(a), std::sin(a));
    const KickedChip c{chip({from.x(), from.y(), kBallRadius_m}, {s * std::cos(el) * u.x(), s * std::cos(el) * u.y(), s * std::sin(el)})};
    const auto g = sightings(c, 0.0, 6, {kCamA}, kVisionSigma_m, &rng);
    ChipFitOptions o;
    o.launch = c.launch();
    const BallisticFit without = fit_ballistic(g, 0.0, o);
    o.elevation_prior_deg = 45.0;
    o.elevation_sigma_deg = 15.0;
    const BallisticFit with = fit_ballistic(g, 0.0, o);
    ASSERT_TRUE(with.ok);
    if (!without.ok) continue;
    const double vz = c.flight.v0.z() - kGravity_m_s2 * c.kick_lead_s;  // at the first sighting
    with_error.push_back(std::abs(with.v0_m_s.z() - vz));
    without_error.push_back(std::abs(without.v0_m_s.z() - vz));
  }
  auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double m_with = median(with_error), m_without = median(without_error);
  std::printf("[one camera, 6 frames] median vz error %.2f m/s with the elevation prior, %.2f without (%zu chips)\n",
              m_with, m_without, with_error.size());
  EXPECT_GE(with_error.size(), 90u);
  EXPECT_LT(m_with, 0.6 * m_without);
}

}  // namespace
}  // namespace vigil
