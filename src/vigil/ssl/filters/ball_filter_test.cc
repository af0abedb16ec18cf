#include "vigil/ssl/filters/ball_filter.h"

#include "vigil/ssl/filters/ball_motion.h"
#include "vigil/ssl/testing/vision_scene.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <random>

namespace vigil {
namespace {

using testing::kDt60;

using Mat4 = BallFilter::Mat4;
using Vec4 = BallFilter::Vec4;

// A model with (almost) no deceleration: the mean then moves at constant
// velocity, which makes the filter an exact linear Kalman filter.
BallModelStraightTwoPhase constant_velocity_model() {
  BallModelStraightTwoPhase m;
  m.acc_slide_m_s2 = 0.0;  // clamped to -1e-9 by ball_motion
  m.acc_roll_m_s2 = 0.0;
  return m;
}

// Symmetric to rounding and no eigenvalue below -tol * (largest one).
void expect_symmetric_psd(const Mat4& P) {
  EXPECT_LE((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-12 * P.cwiseAbs().maxCoeff()) << P;
  const Eigen::Vector4d eig = Eigen::SelfAdjointEigenSolver<Mat4>(P).eigenvalues();
  EXPECT_GE(eig.minCoeff(), -1e-12 * eig.cwiseAbs().maxCoeff()) << P;
}

// The discretised white-acceleration noise of one axis, written out:
// q [dt^3/3 dt^2/2; dt^2/2 dt].
Mat4 hand_q(double sigma_a, double dt) {
  const double q = sigma_a * sigma_a;
  Mat4 Q = Mat4::Zero();
  for (int i = 0; i < 2; ++i) {
    Q(i, i) = q * dt * dt * dt / 3.0;
    Q(i, i + 2) = Q(i + 2, i) = q * dt * dt / 2.0;
    Q(i + 2, i + 2) = q * dt;
  }
  return Q;
}

void update(BallFilter& f, const Eigen::Vector2d& z, double weight, const BallFilterOptions& o) {
  f.update(f.innovation(z, weight, o), o);
}

TEST(BallFilter, InitSetsStateAndCovariance) {
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d(1.0, -2.0), 3.5, o);
  EXPECT_EQ(f.position(), Eigen::Vector2d(1.0, -2.0));
  EXPECT_EQ(f.velocity(), Eigen::Vector2d::Zero());
  EXPECT_EQ(f.time(), 3.5);
  EXPECT_EQ(f.kick_speed(), 0.0);
  const Eigen::Vector4d diag(0.003 * 0.003, 0.003 * 0.003, 9.0, 9.0);
  EXPECT_TRUE(f.covariance().isApprox(Mat4(diag.asDiagonal()), 1e-15)) << f.covariance();
}

TEST(BallFilter, ZeroLengthPredictChangesNothing) {
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d(0.2, 0.3), 1.0, o);
  f.predict(1.0 + kDt60, BallModelStraightTwoPhase{}, o);
  update(f, Eigen::Vector2d(0.22, 0.31), 1.0, o);  // now moving, with cross terms
  const Vec4 x = f.state();
  const Mat4 P = f.covariance();
  const double t = f.time();
  f.predict(t, BallModelStraightTwoPhase{}, o);
  EXPECT_EQ(f.state(), x);
  EXPECT_EQ(f.covariance(), P);
  EXPECT_EQ(f.time(), t);
  // Time going backwards is ignored too.
  f.predict(t - 0.5, BallModelStraightTwoPhase{}, o);
  EXPECT_EQ(f.state(), x);
  EXPECT_EQ(f.covariance(), P);
  EXPECT_EQ(f.time(), t);
  // peek at the filter's own time is the state.
  EXPECT_EQ(f.peek(t, BallModelStraightTwoPhase{}), x);
}

TEST(BallFilter, PredictCovarianceIsConstantVelocityPlusWhiteAcceleration) {
  BallFilterOptions o;
  o.accel_sigma_m_s2 = 0.5;
  o.full_noise_speed_m_s = 0.0;  // the same noise at any speed, as computed by hand below
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  const double dt = 0.1;
  f.predict(dt, BallModelStraightTwoPhase{}, o);
  // P0 = diag(sp^2, sp^2, sv^2, sv^2), F = [I dt I; 0 I]:
  // F P0 F^T = [sp^2 + dt^2 sv^2, dt sv^2; dt sv^2, sv^2] per axis.
  const double sp2 = 0.003 * 0.003, sv2 = 9.0, q = 0.25;
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(f.covariance()(i, i), sp2 + dt * dt * sv2 + q * dt * dt * dt / 3.0, 1e-15);
    EXPECT_NEAR(f.covariance()(i, i + 2), dt * sv2 + q * dt * dt / 2.0, 1e-15);
    EXPECT_NEAR(f.covariance()(i + 2, i + 2), sv2 + q * dt, 1e-15);
  }
  EXPECT_EQ(f.covariance()(0, 1), 0.0);  // the axes stay independent
  EXPECT_EQ(f.covariance()(0, 3), 0.0);
}

TEST(BallFilter, PredictMovesMeanWithBallModel) {
  // A rolling ball (kick speed 0: rolling only) at 1 m/s along x.
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  f.set_motion(Eigen::Vector2d::Zero(), Eigen::Vector2d(1.0, 0.0), 0.0, 0.0);  // kick speed 1
  const double t = 0.5;
  f.predict(t, BallModelStraightTwoPhase{}, o);
  // |v| = 1 > 0.64: slides at -3 for (1 - 0.64) / 3 = 0.12 s, then rolls.
  const double t1 = 0.12, d1 = 1.0 * t1 - 1.5 * t1 * t1;
  const double t2 = t - t1, d2 = 0.64 * t2 - 0.13 * t2 * t2;
  EXPECT_NEAR(f.position().x(), d1 + d2, 1e-12);
  EXPECT_NEAR(f.velocity().x(), 0.64 - 0.26 * t2, 1e-12);
  EXPECT_EQ(f.position().y(), 0.0);
}

TEST(BallFilter, AssumeRollingSkipsTheSlide) {
  // The same ball as above, but known to roll already (a kick seen late):
  // it decelerates at acc_roll from the start, not at acc_slide.
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  f.set_motion(Eigen::Vector2d::Zero(), Eigen::Vector2d(1.0, 0.0), 0.0, 0.0);
  const BallModelStraightTwoPhase m{};
  f.assume_rolling(m);
  EXPECT_NEAR(f.kick_speed(), 1.0 / m.k_switch, 1e-12);
  const double t = 0.5;
  f.predict(t, m, o);
  EXPECT_NEAR(f.position().x(), 1.0 * t + 0.5 * m.acc_roll_m_s2 * t * t, 1e-12);
  EXPECT_NEAR(f.velocity().x(), 1.0 + m.acc_roll_m_s2 * t, 1e-12);
}

TEST(BallFilter, FirstUpdateAveragesEqualVariances) {
  // Right after init the position variance equals one measurement's
  // (weight 1), so the update lands half way and halves the variance; the
  // velocity has no cross term yet and does not move.
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d(1.0, 1.0), 0.0, o);
  const auto in = f.innovation(Eigen::Vector2d(1.004, 0.997), 1.0, o);
  EXPECT_NEAR(in.y.x(), 0.004, 1e-15);
  EXPECT_NEAR(in.y.y(), -0.003, 1e-15);
  EXPECT_NEAR(in.S(0, 0), 2.0 * 9e-6, 1e-18);
  EXPECT_NEAR(in.nis, (0.004 * 0.004 + 0.003 * 0.003) / (2.0 * 9e-6), 1e-9);
  f.update(in, o);
  EXPECT_NEAR(f.position().x(), 1.002, 1e-12);
  EXPECT_NEAR(f.position().y(), 0.9985, 1e-12);
  EXPECT_NEAR(f.covariance()(0, 0), 4.5e-6, 1e-18);
  EXPECT_EQ(f.velocity(), Eigen::Vector2d::Zero());
  EXPECT_NEAR(f.covariance()(2, 2), 9.0, 1e-12);
}

TEST(BallFilter, WeightScalesMeasurementNoise) {
  // R = sigma^2 / w: weight 3 -> the update moves 3/4 of the way.
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  const auto in = f.innovation(Eigen::Vector2d(0.004, 0.0), 3.0, o);
  EXPECT_NEAR(in.S(0, 0), 9e-6 + 3e-6, 1e-18);
  f.update(in, o);
  EXPECT_NEAR(f.position().x(), 0.003, 1e-12);
  EXPECT_NEAR(f.covariance()(0, 0), 9e-6 * 3e-6 / 12e-6, 1e-18);
}

TEST(BallFilter, UpdateClampsSpeedAndRaisesKickSpeed) {
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  f.predict(kDt60, BallModelStraightTwoPhase{}, o);
  update(f, Eigen::Vector2d(1.0, 0.0), 1.0, o);  // 1 m in 1/60 s: 60 m/s
  EXPECT_NEAR(f.velocity().norm(), o.max_speed_m_s, 1e-9);
  EXPECT_NEAR(f.kick_speed(), f.velocity().norm(), 1e-9);
}

TEST(BallFilter, TheManoeuvreGateIsThePredictionWidenedAsTheReUpdateWidensIt) {
  // A ball rolling along x at 1 m/s, seen exactly for half a second; then
  // a sighting 15 mm off its line.
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  for (int k = 1; k <= 30; ++k) {
    f.predict(k * kDt60, constant_velocity_model(), o);
    update(f, Eigen::Vector2d(k * kDt60, 0.0), 1.0, o);
  }
  f.predict(31 * kDt60, constant_velocity_model(), o);
  const Eigen::Vector2d z = f.position() + Eigen::Vector2d(0.0, 0.015);
  const auto plain = f.innovation(z, 1.0, o);
  const auto wide = f.manoeuvre_innovation(z, 1.0, o);
  ASSERT_TRUE(wide.has_value());
  // S grows by the manoeuvre's white acceleration over the frame since the
  // last update: q dt^3 / 3 on the position.
  const double q = o.manoeuvre_accel_sigma_m_s2 * o.manoeuvre_accel_sigma_m_s2;
  EXPECT_NEAR(wide->S(1, 1) - plain.S(1, 1), q * kDt60 * kDt60 * kDt60 / 3.0, 1e-15);
  EXPECT_NEAR(wide->S(0, 1), plain.S(0, 1), 1e-18);
  EXPECT_GE(plain.nis, 16.0) << "outside the ordinary gate (balls.gate_chi2)";
  EXPECT_LT(wide->nis, 16.0) << "inside the widened one";
  EXPECT_EQ(wide->y, plain.y);
  EXPECT_LT(wide->nis, plain.nis);
  // The update widens the same way once the NIS is past manoeuvre_nis: the
  // position lands where an update against the widened S puts it.
  ASSERT_GT(plain.nis, o.manoeuvre_nis);
  BallFilter g = f;
  g.update(plain, o);
  const double gain = (f.covariance()(1, 1) + q * kDt60 * kDt60 * kDt60 / 3.0) / wide->S(1, 1);
  EXPECT_NEAR(g.position().y() - f.position().y(), gain * 0.015, 1e-12);

  // After a gap longer than manoeuvre_max_gap_s, or with the re-update off,
  // update() does not widen, and neither does the gate.
  BallFilter late = f;
  late.predict(31 * kDt60 + o.manoeuvre_max_gap_s, constant_velocity_model(), o);
  EXPECT_FALSE(late.manoeuvre_innovation(z, 1.0, o).has_value());
  BallFilterOptions off = o;
  off.manoeuvre_nis = 0.0;
  EXPECT_FALSE(f.manoeuvre_innovation(z, 1.0, off).has_value());
}

TEST(BallFilter, AGapOfLostFramesWidensThePredictionTheNextSightingMeets) {
  // A ball rolling above full-noise speed (speed factor 1), seen every
  // frame for half a second, then unseen.
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  const double v = 2.0 * o.full_noise_speed_m_s;
  for (int k = 1; k <= 30; ++k) {
    f.predict(k * kDt60, constant_velocity_model(), o);
    update(f, Eigen::Vector2d(v * k * kDt60, 0.0), 1.0, o);
  }
  const double t_seen = 30 * kDt60;
  const Eigen::Vector2d z(v * (t_seen + 0.2), 0.0);
  // Up to gap_min_s nothing is added.
  BallFilter shortgap = f;
  shortgap.predict(t_seen + 0.5 * o.gap_min_s, constant_velocity_model(), o);
  EXPECT_EQ(shortgap.gap_covariance(o), Mat4::Zero());
  // After 0.2 s: the white acceleration of gap_accel_sigma_m_s2 over the
  // whole gap, less what predict() already put in.
  ASSERT_LT(o.gap_min_s, 0.2);
  f.predict(t_seen + 0.2, constant_velocity_model(), o);
  const double q = o.gap_accel_sigma_m_s2 * o.gap_accel_sigma_m_s2 - o.accel_sigma_m_s2 * o.accel_sigma_m_s2;
  const Mat4 want = hand_q(std::sqrt(q), 0.2);
  EXPECT_LT((f.gap_covariance(o) - want).cwiseAbs().maxCoeff(), 1e-15);
  const auto in = f.innovation(z, 1.0, o);
  EXPECT_NEAR(in.S(0, 0), f.covariance()(0, 0) + want(0, 0) + 9e-6, 1e-15);
  EXPECT_LT((f.covariance_with_gap(o) - f.covariance() - want).cwiseAbs().maxCoeff(), 1e-15);
  // The update takes the widening on, and the next gap starts from zero.
  update(f, z, 1.0, o);
  EXPECT_EQ(f.gap_covariance(o), Mat4::Zero());
  expect_symmetric_psd(f.covariance());
  // Off when not above the ordinary noise.
  BallFilterOptions off = o;
  off.gap_accel_sigma_m_s2 = o.accel_sigma_m_s2;
  BallFilter g = shortgap;
  g.predict(t_seen + 0.2, constant_velocity_model(), off);
  EXPECT_EQ(g.gap_covariance(off), Mat4::Zero());
}

TEST(BallFilter, RestartVelocityWidensVelocityCovariance) {
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.003);
  const Eigen::Vector2d v_true(1.0, 0.5);
  for (int k = 1; k <= 60; ++k) {
    const double t = k * kDt60;
    f.predict(t, constant_velocity_model(), o);
    update(f, v_true * t + Eigen::Vector2d(noise(rng), noise(rng)), 1.0, o);
  }
  const Mat4 P_before = f.covariance();
  const Eigen::Vector2d p_before = f.position();
  ASSERT_LT(P_before(2, 2), 0.05) << "converged before the kick";
  ASSERT_LT((f.velocity() - v_true).norm(), 0.3);

  const Eigen::Vector2d v_guess(-2.0, 1.0);
  f.restart_velocity(v_guess, o);
  EXPECT_EQ(f.velocity(), v_guess);
  EXPECT_EQ(f.position(), p_before) << "the position mean is kept";
  EXPECT_NEAR(f.kick_speed(), std::sqrt(5.0), 1e-15);
  // ball_filter.h: the velocity sigma is init_velocity_sigma again (3 m/s),
  // the position covariance is widened ("the next update takes the
  // measurement"), and no cross terms are left.
  const Mat4& P = f.covariance();
  const Eigen::Matrix2d P_vv = P.bottomRightCorner<2, 2>(), P_pv = P.topRightCorner<2, 2>();
  EXPECT_TRUE(P_vv.isApprox(9.0 * Eigen::Matrix2d::Identity(), 1e-15)) << P;
  EXPECT_TRUE(P_pv.isZero()) << P;
  EXPECT_GT(P(2, 2) + P(3, 3), 100.0 * (P_before(2, 2) + P_before(3, 3)));
  EXPECT_GT(P(0, 0), 10.0 * P_before(0, 0));
  EXPECT_EQ(P(0, 0), P(1, 1));
  EXPECT_EQ(P(0, 1), 0.0);
  expect_symmetric_psd(P);

  // The wide velocity lets the next measurements pull the velocity to the
  // ball's new motion quickly.
  const Eigen::Vector2d p_kick = v_true * 1.0, v_new(-2.0, 1.5);
  for (int k = 1; k <= 15; ++k) {
    const double t = 1.0 + k * kDt60;
    f.predict(t, constant_velocity_model(), o);
    update(f, p_kick + v_new * (t - 1.0) + Eigen::Vector2d(noise(rng), noise(rng)), 1.0, o);
  }
  EXPECT_LT((f.velocity() - v_new).norm(), 0.15) << f.velocity().transpose();
}

TEST(BallFilter, SetMotionInflatesCovariance) {
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  const Mat4 P0 = f.covariance();
  f.set_motion(Eigen::Vector2d(1.0, 2.0), Eigen::Vector2d(0.0, -3.0), 0.01, 0.5);
  EXPECT_EQ(f.position(), Eigen::Vector2d(1.0, 2.0));
  EXPECT_EQ(f.velocity(), Eigen::Vector2d(0.0, -3.0));
  EXPECT_NEAR(f.covariance()(0, 0), P0(0, 0) + 1e-4, 1e-15);
  EXPECT_NEAR(f.covariance()(3, 3), P0(3, 3) + 0.25, 1e-12);
  EXPECT_EQ(f.kick_speed(), 3.0);
}

TEST(BallFilterProperty, CovarianceStaysSymmetricPsd) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d(0.0, 0.0), 0.0, o);
  const BallModelStraightTwoPhase m;
  double t = 0.0;
  for (int step = 0; step < 1000; ++step) {
    const double r = u01(rng);
    if (r < 0.45) {
      t += (u01(rng) < 0.1) ? 0.5 * u01(rng) : 0.03 * u01(rng);  // mostly frames, some gaps
      f.predict(t, m, o);
    } else if (r < 0.93) {
      // Measurements near the state, sometimes far (outliers), weights
      // from tiny to several cameras.
      const double spread = u01(rng) < 0.1 ? 0.5 : 0.005;
      const Eigen::Vector2d z = f.position() + spread * Eigen::Vector2d(n01(rng), n01(rng));
      update(f, z, 0.01 + 3.0 * u01(rng), o);
      ASSERT_LE(f.velocity().norm(), o.max_speed_m_s + 1e-9);
    } else if (r < 0.97) {
      f.restart_velocity(Eigen::Vector2d(3.0 * n01(rng), 3.0 * n01(rng)), o);
    } else {
      f.set_motion(f.position(), Eigen::Vector2d(n01(rng), n01(rng)), 0.01 * u01(rng), 0.3 * u01(rng));
    }
    SCOPED_TRACE(step);
    expect_symmetric_psd(f.covariance());
    ASSERT_TRUE(f.state().allFinite());
  }
}

// --- a kicked ball, tracked at 60 Hz with 3 mm noise --------------------------

// Truth of a ball kicked at s0 along u at t = 0 under the default two-phase
// model, by hand: slide at -3 to 0.64 s0, roll at -0.26 to rest.
Eigen::Vector2d kicked_ball_truth(const Eigen::Vector2d& p0, const Eigen::Vector2d& u, double s0, double t) {
  const double s1 = 0.64 * s0, t1 = (s0 - s1) / 3.0, t2 = s1 / 0.26;
  double d;
  if (t <= t1) {
    d = s0 * t - 1.5 * t * t;
  } else {
    const double tr = std::min(t - t1, t2);
    d = (s0 * s0 - s1 * s1) / 6.0 + s1 * tr - 0.13 * tr * tr;
  }
  return p0 + d * u;
}

struct RmseResult {
  double raw_m, filtered_m, predicted_m;  // predicted: the filter's own sqrt(trace P_pp)
};

// 20 seeded runs of the kicked ball, 4 s each at 60 Hz with 3 mm noise;
// errors counted after the first 0.5 s (velocity being learned).
RmseResult kicked_ball_rmse(const BallFilterOptions& o) {
  const BallModelStraightTwoPhase m;
  const Eigen::Vector2d p0(-2.0, -1.0), u = Eigen::Vector2d(std::cos(0.5), std::sin(0.5));
  const double s0 = 3.0;
  double raw2 = 0.0, filt2 = 0.0, pred2 = 0.0;
  int n = 0;
  for (int run = 0; run < 20; ++run) {
    std::mt19937_64 rng(1000 + run);
    std::normal_distribution<double> noise(0.0, 0.003);
    BallFilter f;
    for (int k = 0; k <= 240; ++k) {
      const double t = k * kDt60;
      const Eigen::Vector2d truth = kicked_ball_truth(p0, u, s0, t);
      const Eigen::Vector2d z = truth + Eigen::Vector2d(noise(rng), noise(rng));
      if (k == 0) {
        f.init(z, t, o);
        continue;
      }
      f.predict(t, m, o);
      update(f, z, 1.0, o);
      if (t < 0.5) continue;
      raw2 += (z - truth).squaredNorm();
      filt2 += (f.position() - truth).squaredNorm();
      pred2 += f.covariance()(0, 0) + f.covariance()(1, 1);
      ++n;
    }
  }
  return {std::sqrt(raw2 / n), std::sqrt(filt2 / n), std::sqrt(pred2 / n)};
}

TEST(BallFilter, FilteredRmseWellBelowRawNoiseOnKickedBall) {
  // Default tuning (accel_sigma 0.05 m/s^2; pushes are followed by the
  // manoeuvre re-update): measured 1.73 mm filtered against 4.24 mm raw (2D
  // RMSE), and the filter's own covariance predicts 1.85 mm.
  const RmseResult r = kicked_ball_rmse(BallFilterOptions{});
  RecordProperty("raw_rmse_mm", std::to_string(1000 * r.raw_m));
  RecordProperty("filtered_rmse_mm", std::to_string(1000 * r.filtered_m));
  RecordProperty("predicted_rmse_mm", std::to_string(1000 * r.predicted_m));
  EXPECT_NEAR(r.raw_m, 0.003 * std::sqrt(2.0), 0.0003);
  EXPECT_LT(r.filtered_m, 0.5 * r.raw_m) << "raw " << r.raw_m << " filtered " << r.filtered_m;
  EXPECT_LT(r.filtered_m, 1.1 * r.predicted_m) << "no worse than the filter believes";
}

TEST(BallFilter, SmallerProcessNoiseFiltersMore) {
  // The default 0.05 m/s^2 against 0.2: measured 1.73 and 2.14 mm against
  // 4.24 mm raw.
  BallFilterOptions loose;
  loose.accel_sigma_m_s2 = 0.2;
  const RmseResult r = kicked_ball_rmse(BallFilterOptions{});
  EXPECT_LT(r.filtered_m, 0.6 * r.raw_m) << "raw " << r.raw_m << " filtered " << r.filtered_m;
  EXPECT_LT(r.filtered_m, kicked_ball_rmse(loose).filtered_m);
}

// --- consistency: NEES over seeded Monte Carlo runs ---------------------------

// Truth follows exactly the filter's assumptions: constant velocity plus
// discretised white acceleration noise of the nominal density, initial
// velocity drawn from the filter's initial covariance, measurement noise
// sigma. For a plain Kalman filter e^T P^-1 e is then chi-squared with 4
// degrees of freedom: mean 4. Returns the mean over all runs and steps.
double mean_nees(const BallFilterOptions& o) {
  const BallModelStraightTwoPhase m = constant_velocity_model();
  const Mat4 L = hand_q(o.accel_sigma_m_s2, kDt60).llt().matrixL();
  constexpr int kRuns = 300, kSteps = 90;
  double nees_sum = 0.0;
  int n = 0;
  for (int run = 0; run < kRuns; ++run) {
    std::mt19937_64 rng(500 + run);
    std::normal_distribution<double> n01(0.0, 1.0);
    Vec4 x;  // truth
    x << 0.0, 0.0, o.init_velocity_sigma_m_s * n01(rng), o.init_velocity_sigma_m_s * n01(rng);
    const double sz = o.measurement_sigma_m;
    BallFilter f;
    f.init(x.head<2>() + sz * Eigen::Vector2d(n01(rng), n01(rng)), 0.0, o);
    for (int k = 1; k <= kSteps; ++k) {
      Vec4 w;
      w << n01(rng), n01(rng), n01(rng), n01(rng);
      x.head<2>() += kDt60 * x.tail<2>();
      x += L * w;
      f.predict(k * kDt60, m, o);
      update(f, x.head<2>() + sz * Eigen::Vector2d(n01(rng), n01(rng)), 1.0, o);
      const Vec4 e = x - f.state();
      nees_sum += e.dot(f.covariance().ldlt().solve(e));
      ++n;
    }
  }
  return nees_sum / n;
}

// The mean NEES of a filter with init_velocity_sigma 1 m/s (the truth's
// initial velocity spread) and the given noise scale limit, printed.
double measured_nees(double max_noise_scale, const char* what) {
  BallFilterOptions o;
  o.init_velocity_sigma_m_s = 1.0;
  o.max_noise_scale = max_noise_scale;
  o.full_noise_speed_m_s = 0.0;  // the truth's noise does not depend on speed
  const double nees = mean_nees(o);
  std::printf("[ BallFilter ] mean NEES, %s: %.3f (state dimension 4)\n", what, nees);
  return nees;
}

TEST(BallFilter, NeesOfPlainKalmanFilterIsStateDimension) {
  // max_noise_scale 1 switches the adaptive process noise off. 27000
  // correlated samples: the mean is within about +-0.1 of 4 (measured 4.01).
  const double nees = measured_nees(1.0, "plain Kalman filter");
  EXPECT_GT(nees, 3.7);
  EXPECT_LT(nees, 4.3);
}

TEST(BallFilter, NeesWithAdaptiveNoiseIsNearStateDimension) {
  // The default filter scales Q up whenever the running NIS exceeds 2, never
  // down: a little conservative, so slightly below 4 (measured 3.86).
  const double nees = measured_nees(BallFilterOptions{}.max_noise_scale, "default (adaptive) filter");
  EXPECT_GT(nees, 3.3);
  EXPECT_LT(nees, 4.3);
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

TEST(BallFilter, ABallAtRestKeepsATightCovarianceSoAKickFailsTheGate) {
  // Speed-dependent process noise: unseen for a while, a ball at rest grows
  // a fraction of the spread a rolling ball does, in the covariance the
  // next sighting is gated against (with the gap's widening).
  BallFilterOptions o;
  const BallModelStraightTwoPhase model{};
  auto spread_after_gap = [&](double speed, double gap_s) {
    BallFilter f;
    f.init(Eigen::Vector2d::Zero(), 0.0, o);
    f.restart_velocity(Eigen::Vector2d(speed, 0.0), o);
    for (int k = 1; k <= 30; ++k) {  // converge on a clean track first
      f.predict(k / 60.0, model, o);
      const Eigen::Vector2d z = f.position();
      f.update(f.innovation(z, 1.0, o), o);
    }
    f.predict(30 / 60.0 + gap_s, model, o);
    return std::sqrt(f.covariance_with_gap(o)(1, 1));  // across the motion
  };
  // (The spread also carries the velocity uncertainty both tracks converged
  // to: measured 3.3 vs 60 mm after 0.5 s, 20 vs 553 mm after 3 s, as long
  // as a primary hidden under a robot may stay unseen.)
  for (double gap_s : {0.5, 3.0}) {
    const double at_rest = spread_after_gap(0.0, gap_s), rolling = spread_after_gap(o.full_noise_speed_m_s, gap_s);
    EXPECT_LT(at_rest, 0.3 * rolling) << gap_s << " s: " << at_rest << " vs " << rolling;
    EXPECT_LT(at_rest, 0.025) << gap_s << " s";
  }
}

TEST(BallFilter, AKickSeenAfterAGapKeepsItsGuessedVelocity) {
  // A ball at rest, then unseen for half a second and seen 1.5 m away: the
  // kick path restarts the velocity at its guess, and the update that takes
  // the sighting moves the position only (the restart's covariance has no
  // cross term; a gap widening counted from the old sighting would add one,
  // and hand the velocity the whole jump).
  BallFilterOptions o;
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  for (int k = 1; k <= 30; ++k) {
    f.predict(k * kDt60, constant_velocity_model(), o);
    update(f, Eigen::Vector2d::Zero(), 1.0, o);
  }
  f.predict(30 * kDt60 + 0.5, constant_velocity_model(), o);
  const Eigen::Vector2d v_guess(3.0, 0.0);
  f.restart_velocity(v_guess, o);
  EXPECT_EQ(f.gap_covariance(o), Mat4::Zero());
  update(f, Eigen::Vector2d(1.5, 0.0), 1.0, o);
  EXPECT_NEAR(f.velocity().x(), v_guess.x(), 1e-9);
  EXPECT_NEAR(f.position().x(), 1.5, 0.01);
}

TEST(Kalman, AWidenedUpdateIsTheUpdateAgainstTheWidenedCovariance) {
  // apply_update_widened recovers R from S: with Q_extra it must equal a
  // plain update computed against P + Q_extra from the start.
  Mat4 P = Mat4::Identity() * 1e-4;
  P(0, 2) = P(2, 0) = 2e-5;
  Vec4 x(1.0, 2.0, 0.5, -0.5);
  const kalman::Mat<2, 4> H = (kalman::Mat<2, 4>() << 1, 0, 0, 0, 0, 1, 0, 0).finished();
  const kalman::Mat<2> R = kalman::Mat<2>::Identity() * 9e-6;
  const Mat4 Q = kalman::white_acceleration_q_cv<2>(kalman::Vec<2>(16.0, 16.0), 1.0 / 60.0);
  const kalman::Vec<2> y(0.02, -0.01);
  Vec4 xa = x, xb = x;
  Mat4 Pa = P, Pb = P + Q;
  kalman::apply_update_widened<4, 2>(xa, Pa, H, kalman::innovation<4, 2>(y, P, H, R), Q);
  kalman::apply_update<4, 2>(xb, Pb, H, kalman::innovation<4, 2>(y, Pb, H, R));
  EXPECT_LT((xa - xb).norm(), 1e-12);
  EXPECT_LT((Pa - Pb).norm(), 1e-15);
}

// The head forms (H = [I 0], what the robot and ball filters measure) skip
// H's products: on random covariances they must give the very numbers of
// the general forms, plain and widened.
TEST(Kalman, TheHeadFormsGiveTheGeneralFormsNumbersExactly) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n01;
  kalman::Mat<3, 6> H = kalman::Mat<3, 6>::Zero();
  H(0, 0) = H(1, 1) = H(2, 2) = 1.0;
  for (int trial = 0; trial < 200; ++trial) {
    kalman::Mat<6> A;
    for (int i = 0; i < 36; ++i) A(i) = n01(rng);
    const kalman::Mat<6> P = A * A.transpose() * 1e-3 + kalman::Mat<6>::Identity() * 1e-6;
    kalman::Vec<6> x;
    for (int i = 0; i < 6; ++i) x(i) = n01(rng);
    const kalman::Vec<3> y(n01(rng) * 0.01, n01(rng) * 0.01, n01(rng) * 0.01);
    const kalman::Mat<3> R = kalman::Mat<3>::Identity() * (1e-5 * (1 + trial % 7));
    const auto general = kalman::innovation<6, 3>(y, P, H, R);
    const auto head = kalman::innovation_of_head<6, 3>(y, P, R);
    ASSERT_EQ(general.S, head.S);
    ASSERT_EQ(general.nis, head.nis);
    kalman::Vec<6> xa = x, xb = x;
    kalman::Mat<6> Pa = P, Pb = P;
    kalman::apply_update<6, 3>(xa, Pa, H, general);
    kalman::apply_update_of_head<6, 3>(xb, Pb, head);
    ASSERT_EQ(xa, xb);
    ASSERT_EQ(Pa, Pb);
    const kalman::Mat<6> Q = kalman::white_acceleration_q_cv<3>(kalman::Vec<3>(4.0, 4.0, 9.0), 0.05);
    xa = xb = x;
    Pa = Pb = P;
    kalman::apply_update_widened<6, 3>(xa, Pa, H, general, Q);
    kalman::apply_update_of_head_widened<6, 3>(xb, Pb, head, Q);
    ASSERT_EQ(xa, xb);
    ASSERT_EQ(Pa, Pb);
  }
}

// A ball rolls at constant velocity along x, seen without noise every frame,
// and is pushed sideways (0.5 m/s) at t = 1 s. Returns the sum of squared
// position errors over the 15 frames after the push.
double squared_error_after_push(const BallFilterOptions& o) {
  const BallModelStraightTwoPhase model = constant_velocity_model();
  BallFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, o);
  const Eigen::Vector2d v_before(2.0, 0.0), v_after(2.0, 0.5);
  const double t_push = 1.0;
  double sum = 0.0;
  for (int k = 1; k <= 75; ++k) {
    const double t = k * kDt60;
    const Eigen::Vector2d truth =
        t <= t_push ? Eigen::Vector2d(v_before * t) : Eigen::Vector2d(v_before * t_push + v_after * (t - t_push));
    f.predict(t, model, o);
    f.update(f.innovation(truth, 1.0, o), o);
    if (t > t_push) sum += (f.position() - truth).squaredNorm();
  }
  return sum;
}

TEST(BallFilter, AManoeuvreIsFollowedInTheFrameItShows) {
  BallFilterOptions on;
  BallFilterOptions off = on;
  off.manoeuvre_nis = 0.0;
  const double with = squared_error_after_push(on), without = squared_error_after_push(off);
  EXPECT_LT(with, 0.6 * without) << with << " vs " << without;
}

TEST(BallFilter, AfterAGapTheManoeuvreReUpdateStaysOut) {
  // Across lost frames the prediction is uncertain already: a surprising
  // measurement after the gap is taken as by the plain filter.
  BallFilterOptions on;
  BallFilterOptions off = on;
  off.manoeuvre_nis = 0.0;
  const BallModelStraightTwoPhase model = constant_velocity_model();
  BallFilter a, b;
  a.init(Eigen::Vector2d::Zero(), 0.0, on);
  b.init(Eigen::Vector2d::Zero(), 0.0, off);
  for (int k = 1; k <= 60; ++k) {
    const Eigen::Vector2d z(1.0 * k * kDt60, 0.0);
    a.predict(k * kDt60, model, on);
    b.predict(k * kDt60, model, off);
    a.update(a.innovation(z, 1.0, on), on);
    b.update(b.innovation(z, 1.0, off), off);
  }
  // 10 frames unseen (predicted every frame, as the tracker does), then a
  // measurement 10 cm off the straight line.
  for (int k = 61; k <= 71; ++k) {
    a.predict(k * kDt60, model, on);
    b.predict(k * kDt60, model, off);
  }
  const Eigen::Vector2d z(71 * kDt60, 0.1);
  const auto in = a.innovation(z, 1.0, on);
  ASSERT_GT(in.nis, on.manoeuvre_nis);
  a.update(in, on);
  b.update(b.innovation(z, 1.0, off), off);
  EXPECT_NEAR((a.state() - b.state()).norm(), 0.0, 1e-12);
}

// The tracker restarts the velocity at a kick (or at a ball that left the
// gate after a gap: the same branch) with a guess clamped to a typical kick
// speed, 3 m/s, and the estimate climbs to the truth over the next frames.
// grSim's ball (slide -10 m/s^2, roll -0.7 m/s^2, k_switch 0.7), at 0.4 s
// after the restart, then unseen for 6 frames. Returns the mean and worst
// position error at the gap's end over 10 seeds (3 mm of noise).
// rolling: it rolls at 3.3 m/s all along (a kick declared after a gap, as in
// vanish_b05); else kicked at 4.6 m/s a frame before the restart (it rolls
// from 3.22 m/s after 0.14 s).
std::pair<double, double> gap_error_after_restart(bool rolling) {
  BallFilterOptions o;
  BallModelStraightTwoPhase m;
  m.acc_slide_m_s2 = -10.0;
  m.acc_roll_m_s2 = -0.7;
  m.k_switch = 0.7;
  const double s0 = rolling ? 3.3 : 4.6, s_kick = rolling ? s0 / m.k_switch : s0;
  auto truth = [&](double t) {
    return advance_ball(Eigen::Vector2d::Zero(), Eigen::Vector2d(s0, 0.0), t, m, s_kick).p_m;
  };
  double sum = 0.0, worst = 0.0;
  const int runs = 10;
  for (int seed = 1; seed <= runs; ++seed) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, 0.003);
    BallFilter f;
    f.init(truth(0.0), 0.0, o);
    f.predict(kDt60, m, o);  // seen first a frame after the kick
    f.restart_velocity(Eigen::Vector2d(3.0, 0.0), o);
    for (int k = 1; k <= 24; ++k) {
      const double t = k * kDt60;
      f.predict(t, m, o);
      update(f, truth(t) + Eigen::Vector2d(noise(rng), noise(rng)), 1.0, o);
    }
    f.predict(30 * kDt60, m, o);
    const double e = (f.position() - truth(30 * kDt60)).norm();
    sum += e;
    worst = std::max(worst, e);
  }
  return {sum / runs, worst};
}

// Raising the kick speed to the speed estimate itself whenever that is
// higher started a new slide from it: a rolling ball restarted at 3 m/s
// then slid at -10 m/s^2 from the speed the updates showed down to 0.7 of
// it (measured over the 10 seeds: 40 mm mean error after the gap, 54 worst;
// now 11 and 39: the first update's speed is only a frame's slide above the
// estimate, which may still slide the ball). A true kick's climbing
// estimate ended its slide early (17 mm mean, 39 worst; now 12 and 36: the
// restart comes a frame after the kick, which the filter cannot know).
TEST(BallFilter, AClimbingVelocityEstimateDoesNotRestartTheSlide) {
  const auto [rolling_mean, rolling_worst] = gap_error_after_restart(/*rolling=*/true);
  const auto [kicked_mean, kicked_worst] = gap_error_after_restart(/*rolling=*/false);
  std::printf("[kick speed] error after a 6-frame gap, rolling ball restarted: mean %.1f mm, worst %.1f; kicked: "
              "mean %.1f, worst %.1f\n",
              1000 * rolling_mean, 1000 * rolling_worst, 1000 * kicked_mean, 1000 * kicked_worst);
  EXPECT_LT(rolling_mean, 0.02);
  EXPECT_LT(kicked_mean, 0.015);
}

}  // namespace
}  // namespace vigil
