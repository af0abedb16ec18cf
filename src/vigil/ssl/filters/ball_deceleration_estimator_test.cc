#include "vigil/ssl/filters/ball_deceleration_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

namespace vigil {
namespace {

// One free-rolling segment: s(t) = v0 t + a t^2 / 2 along u from p0,
// sampled at rate_hz for duration_s, with Gaussian noise (sigma per axis,
// along and across the line) on every sample.
struct Segment {
  Eigen::Vector2d p0 = Eigen::Vector2d(-1.0, 0.5);
  Eigen::Vector2d u = Eigen::Vector2d(0.8, 0.6);
  double t0 = 10.0;  // absolute start time: the fit works in relative time
  double v0 = 2.0, a = -0.4;
  double rate_hz = 60.0, duration_s = 1.0;
  double sigma_m = 0.0;
  double start_behind_m = 0.0;  // start() this far before the first sample
  double cross_jitter_m = 0.0;  // +-this across the line, alternating
};

RollingSegmentFit fit_segment(const Segment& s, std::uint64_t seed = 1) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  RollingSegmentFit fit;
  // Direction given unnormalised on purpose: start() normalises it.
  fit.start(s.p0 - s.start_behind_m * s.u, 3.0 * s.u, s.t0);
  const Eigen::Vector2d across(-s.u.y(), s.u.x());
  const int n = static_cast<int>(std::lround(s.duration_s * s.rate_hz));
  for (int k = 0; k <= n; ++k) {
    const double t = k / s.rate_hz;
    const double d = s.v0 * t + 0.5 * s.a * t * t;
    const double jitter = (k % 2 ? 1.0 : -1.0) * s.cross_jitter_m;
    const Eigen::Vector2d z = s.p0 + d * s.u + jitter * across + s.sigma_m * Eigen::Vector2d(noise(rng), noise(rng));
    fit.add(z, s.t0 + t);
  }
  return fit;
}

// The fitted [s0, v0, a] of a noise-free segment.
void expect_coefficients(const RollingSegmentFit& fit, double s0, double v0, double a) {
  Eigen::Vector3d c;
  ASSERT_TRUE(fit.solve(c));
  EXPECT_NEAR(c(0), s0, 1e-9);
  EXPECT_NEAR(c(1), v0, 1e-8);
  EXPECT_NEAR(c(2), a, 1e-7);
}

TEST(RollingSegmentFit, NoiseFreeSamplesGiveExactCoefficients) {
  const RollingSegmentFit fit = fit_segment(Segment{});
  EXPECT_TRUE(fit.active());
  EXPECT_EQ(fit.samples(), 61);
  EXPECT_NEAR(fit.duration(), 1.0, 1e-9);
  expect_coefficients(fit, 0.0, 2.0, -0.4);
}

TEST(RollingSegmentFit, OffsetStartIsTheConstantTerm) {
  // The fit's origin is where start() was called; samples begin 0.3 m on.
  Segment s;
  s.start_behind_m = 0.3;
  expect_coefficients(fit_segment(s), 0.3, 2.0, -0.4);
}

TEST(RollingSegmentFit, CrossTrackOffsetsDoNotMatter) {
  // Only the component along u enters the fit: 5 cm either side is ignored.
  Segment s;
  s.cross_jitter_m = 0.05;
  expect_coefficients(fit_segment(s), 0.0, 2.0, -0.4);
}

TEST(RollingSegmentFit, NoisySamplesFitTheDeceleration) {
  // 3 mm noise, 61 samples over 1 s: a quadratic fit's c2 has standard
  // deviation about sigma sqrt(180 / N) / T^2 = 0.0052, a = 2 c2: 0.010.
  Segment s;
  s.sigma_m = 0.003;
  double sum = 0.0;
  constexpr int kRuns = 50;
  for (int run = 0; run < kRuns; ++run) {
    Eigen::Vector3d c;
    ASSERT_TRUE(fit_segment(s, 100 + run).solve(c));
    EXPECT_NEAR(c(2), -0.4, 0.06) << "run " << run;  // about 4.5 sigma
    EXPECT_NEAR(c(1), 2.0, 0.03) << "run " << run;
    sum += c(2);
  }
  EXPECT_NEAR(sum / kRuns, -0.4, 0.01);  // the fit is unbiased
}

TEST(RollingSegmentFit, SingularWhenAllSamplesAtOneTime) {
  RollingSegmentFit fit;
  fit.start(Eigen::Vector2d::Zero(), Eigen::Vector2d::UnitX(), 0.0);
  for (int k = 0; k < 30; ++k) fit.add(Eigen::Vector2d(0.001 * k, 0.0), 0.0);
  Eigen::Vector3d c;
  EXPECT_FALSE(fit.solve(c));
}

TEST(RollingSegmentFit, IgnoresSamplesWhenInactive) {
  RollingSegmentFit fit;
  EXPECT_FALSE(fit.active());
  fit.add(Eigen::Vector2d::Zero(), 1.0);
  EXPECT_EQ(fit.samples(), 0);
  fit.start(Eigen::Vector2d::Zero(), Eigen::Vector2d::UnitX(), 0.0);
  fit.add(Eigen::Vector2d::Zero(), 0.1);
  fit.stop();
  EXPECT_FALSE(fit.active());
  fit.add(Eigen::Vector2d::Zero(), 0.2);
  EXPECT_EQ(fit.samples(), 1);
  EXPECT_NEAR(fit.duration(), 0.1, 1e-15);
}

TEST(BallDecelerationEstimator, LearnsDecelerationFromNoisySegments) {
  const DecelerationEstimatorOptions o;
  BallDecelerationEstimator est;
  Segment s;
  s.sigma_m = 0.003;
  s.a = -0.3;
  for (int i = 0; i < 10; ++i) {
    s.v0 = 1.0 + 0.2 * i;
    EXPECT_TRUE(est.add_segment(fit_segment(s, 7 + i), o)) << "segment " << i;
  }
  EXPECT_EQ(est.segments(), 10);
  EXPECT_TRUE(est.ready(o));
  EXPECT_NEAR(est.acc_roll_m_s2(), -0.3, 0.015);
}

TEST(BallDecelerationEstimator, WeightsSegmentsBySampleCount) {
  DecelerationEstimatorOptions o;
  BallDecelerationEstimator est;
  Segment a;  // 61 samples at -0.4
  Segment b;  // 121 samples at -0.2 (2 s at 60 Hz)
  b.a = -0.2;
  b.duration_s = 2.0;
  ASSERT_TRUE(est.add_segment(fit_segment(a), o));
  ASSERT_TRUE(est.add_segment(fit_segment(b), o));
  EXPECT_NEAR(est.acc_roll_m_s2(), (61 * -0.4 + 121 * -0.2) / (61.0 + 121.0), 1e-7);
}

TEST(BallDecelerationEstimator, ReadyOnlyAfterEnoughSamples) {
  DecelerationEstimatorOptions o;  // min_total_weight 60
  BallDecelerationEstimator est;
  EXPECT_FALSE(est.ready(o));
  EXPECT_EQ(est.acc_roll_m_s2(), 0.0);
  Segment s;
  s.duration_s = 0.5;  // 31 samples
  ASSERT_TRUE(est.add_segment(fit_segment(s), o));
  EXPECT_FALSE(est.ready(o));
  ASSERT_TRUE(est.add_segment(fit_segment(s), o));  // 62 >= 60
  EXPECT_TRUE(est.ready(o));
  EXPECT_NEAR(est.acc_roll_m_s2(), -0.4, 1e-6);
}

TEST(BallDecelerationEstimator, RejectsTooFewSamples) {
  const DecelerationEstimatorOptions o;  // min 20 samples
  Segment s;
  s.rate_hz = 15.0;  // 1 s at 15 Hz: 16 samples
  BallDecelerationEstimator est;
  EXPECT_FALSE(est.add_segment(fit_segment(s), o));
  EXPECT_EQ(est.segments(), 0);
  EXPECT_FALSE(est.ready(o));
}

TEST(BallDecelerationEstimator, RejectsTooShortSegments) {
  const DecelerationEstimatorOptions o;  // min 0.3 s
  Segment s;
  s.rate_hz = 120.0;
  s.duration_s = 0.25;  // 31 samples, enough, but only 0.25 s
  BallDecelerationEstimator est;
  EXPECT_FALSE(est.add_segment(fit_segment(s), o));
  s.duration_s = 0.35;  // the same rate, long enough
  EXPECT_TRUE(est.add_segment(fit_segment(s), o));
}

TEST(BallDecelerationEstimator, RejectsTooSlowSegments) {
  const DecelerationEstimatorOptions o;  // v0 >= 0.25, v_end >= 0.125
  BallDecelerationEstimator est;
  Segment s;
  s.v0 = 0.2;  // slower than min_speed from the start
  s.a = -0.05;
  EXPECT_FALSE(est.add_segment(fit_segment(s), o));
  s.v0 = 0.3;  // fast at the start, 0.3 - 0.5 * 0.4 = 0.1 m/s at the end
  s.a = -0.5;
  s.rate_hz = 120.0;
  s.duration_s = 0.4;
  EXPECT_FALSE(est.add_segment(fit_segment(s), o));
  s.duration_s = 0.3;  // 0.15 m/s at the end: accepted
  EXPECT_TRUE(est.add_segment(fit_segment(s), o));
  EXPECT_EQ(est.segments(), 1);
}

TEST(BallDecelerationEstimator, RejectsImplausibleDeceleration) {
  const DecelerationEstimatorOptions o;  // a in [-3, -0.02]
  BallDecelerationEstimator est;
  Segment s;
  s.v0 = 5.0;
  s.a = -3.5;  // sliding, not rolling
  EXPECT_FALSE(est.add_segment(fit_segment(s), o));
  s.v0 = 1.0;
  s.a = 0.1;  // speeding up: pushed
  EXPECT_FALSE(est.add_segment(fit_segment(s), o));
  s.a = -0.01;
  EXPECT_FALSE(est.add_segment(fit_segment(s), o));
  EXPECT_EQ(est.segments(), 0);
}

}  // namespace
}  // namespace vigil
