#include "vigil/ssl/filters/robot_filter.h"
#include "vigil/ssl/testing/vision_scene.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace vigil {
namespace {

using testing::kDt60;

using Mat6 = RobotFilter::Mat6;
using Vec6 = RobotFilter::Vec6;

constexpr double kPi_ = 3.14159265358979323846;

// The signed angle from b to a, in (-pi, pi], computed with atan2 (not with
// the wrap_angle the filter uses).
double angle_diff(double a, double b) { return std::atan2(std::sin(a - b), std::cos(a - b)); }

void pose_update(RobotFilter& f, const Eigen::Vector2d& p, double theta, double w, const RobotFilterOptions& o) {
  f.update_pose(f.innovation_pose(p, theta, w, o), o);
}

TEST(RobotFilter, InitWrapsOrientation) {
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d(1.0, 2.0), 3.0 * kPi_ / 2.0, 0.5, o);  // 270 deg = -90 deg
  EXPECT_NEAR(f.orientation(), -kPi_ / 2.0, 1e-12);
  EXPECT_EQ(f.velocity(), Eigen::Vector2d::Zero());
  EXPECT_EQ(f.angular_velocity(), 0.0);
  EXPECT_NEAR(f.covariance()(2, 2), 0.035 * 0.035, 1e-18);
  EXPECT_NEAR(f.covariance()(5, 5), 100.0, 1e-12);
}

TEST(RobotFilter, PredictIsConstantVelocityAndWraps) {
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d::Zero(), 3.0, 0.0, o);
  // Noise-free poses of a robot moving at (0.5, -0.25) m/s and turning at
  // 2 rad/s give the filter a velocity and a turn rate to carry forward.
  for (int k = 1; k <= 120; ++k) {
    const double t = k * kDt60;
    f.predict(t, o);
    pose_update(f, Eigen::Vector2d(0.5 * t, -0.25 * t), 3.0 + 2.0 * t, 1.0, o);
  }
  const Vec6 x = f.state();
  const double dt = 0.2;
  const Vec6 y = f.peek(f.time() + dt);
  EXPECT_NEAR(y(0), x(0) + dt * x(3), 1e-12);
  EXPECT_NEAR(y(1), x(1) + dt * x(4), 1e-12);
  EXPECT_NEAR(angle_diff(y(2), x(2) + dt * x(5)), 0.0, 1e-12);
  EXPECT_GE(y(2), -kPi_);
  EXPECT_LT(y(2), kPi_);
  EXPECT_EQ(y.tail<3>(), x.tail<3>());
  f.predict(f.time() + dt, o);
  EXPECT_TRUE(f.state().isApprox(y, 1e-12));
}

TEST(RobotFilter, OrientationInnovationIsWrapped) {
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d::Zero(), 3.0, 0.0, o);
  // Seen at -3.1 rad: 0.1832 rad further counter-clockwise, not 6.1 back.
  const auto in = f.innovation_pose(Eigen::Vector2d::Zero(), -3.1, 1.0, o);
  EXPECT_NEAR(in.y(2), 2.0 * kPi_ - 6.1, 1e-12);
  // Equal variances: the update lands half way, on the short arc.
  f.update_pose(in, o);
  EXPECT_NEAR(f.orientation(), 3.0 + (2.0 * kPi_ - 6.1) / 2.0, 1e-12);
}

TEST(RobotFilter, UpdateAcrossPiWrapsTheMean) {
  // 3.1 and -3.0 rad are 0.1832 rad apart across +-pi; their mean is
  // 3.1 + 0.0916 = 3.1916 rad, i.e. -3.0916 rad after wrapping.
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d::Zero(), 3.1, 0.0, o);
  pose_update(f, Eigen::Vector2d::Zero(), -3.0, 1.0, o);
  const double want = 3.1 + (2.0 * kPi_ - 6.1) / 2.0 - 2.0 * kPi_;
  EXPECT_NEAR(f.orientation(), want, 1e-12);
  EXPECT_GE(f.orientation(), -kPi_);
  EXPECT_LT(f.orientation(), kPi_);
  // A measurement given unwrapped (far outside [-pi, pi)) means the same.
  RobotFilter g;
  g.init(Eigen::Vector2d::Zero(), 3.1, 0.0, o);
  pose_update(g, Eigen::Vector2d::Zero(), -3.0 + 6.0 * kPi_, 1.0, o);
  EXPECT_NEAR(g.orientation(), want, 1e-9);
}

// A robot driving a circle while turning at constant rate omega, measured
// at 60 Hz with the filter's nominal noise; the orientation measurement is
// wrapped to [-pi, pi) as SSL-Vision sends it. A spin would show as an
// orientation error near pi or a turn-rate error of 2 pi / dt = 377 rad/s;
// the bounds are far below both, and above what 0.035 rad of measurement
// noise does (measured: max 0.09 rad, turn-rate RMS about 0.85 rad/s, mean
// under 0.02 rad/s).
void track_turning_robot(double omega, double theta0, std::uint64_t seed) {
  RobotFilterOptions o;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> np(0.0, o.position_sigma_m), na(0.0, o.orientation_sigma_rad);
  auto wrapped = [](double a) { return std::atan2(std::sin(a), std::cos(a)); };
  auto truth_p = [&](double t) { return Eigen::Vector2d(std::cos(0.8 * t), std::sin(0.8 * t)); };
  RobotFilter f;
  int crossings = 0, n = 0;
  double prev_meas = 0.0, omega_err_sum = 0.0, omega_err2 = 0.0;
  for (int k = 0; k <= 240; ++k) {  // 4 s: several passes through +-pi
    const double t = k * kDt60;
    const double theta = theta0 + omega * t;
    const double z_theta = wrapped(theta + na(rng));
    const Eigen::Vector2d z_p = truth_p(t) + Eigen::Vector2d(np(rng), np(rng));
    if (k == 0) {
      f.init(z_p, z_theta, t, o);
    } else {
      if (std::abs(z_theta - prev_meas) > kPi_) ++crossings;
      f.predict(t, o);
      pose_update(f, z_p, z_theta, 1.0, o);
    }
    prev_meas = z_theta;
    ASSERT_GE(f.orientation(), -kPi_);
    ASSERT_LT(f.orientation(), kPi_);
    if (k < 30) continue;  // omega still being learned (starts at 0)
    const double err = angle_diff(f.orientation(), theta);
    ASSERT_LT(std::abs(err), 0.15) << "step " << k << ": estimate " << f.orientation() << ", truth " << wrapped(theta);
    ASSERT_NEAR(f.angular_velocity(), omega, 4.0) << "step " << k;
    ASSERT_LT((f.position() - truth_p(t)).norm(), 0.02) << "step " << k;
    omega_err_sum += f.angular_velocity() - omega;
    omega_err2 += (f.angular_velocity() - omega) * (f.angular_velocity() - omega);
    ++n;
  }
  EXPECT_GE(crossings, 2) << "the test must actually cross +-pi";
  EXPECT_LT(std::abs(omega_err_sum / n), 0.2) << "turn rate unbiased";
  EXPECT_LT(std::sqrt(omega_err2 / n), 1.3) << "turn rate RMS error";
}

TEST(RobotFilter, TurningThroughPiCounterClockwiseIsNoSpin) { track_turning_robot(3.0, 2.5, 1); }
TEST(RobotFilter, TurningThroughPiClockwiseIsNoSpin) { track_turning_robot(-4.0, -2.5, 2); }
TEST(RobotFilter, FastTurnThroughPiIsNoSpin) { track_turning_robot(10.0, 0.0, 3); }

TEST(RobotFilter, PositionOnlyUpdateLeavesOrientationUnchanged) {
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d(0.0, 0.0), 1.0, 0.0, o);
  for (int k = 1; k <= 30; ++k) {
    const double t = k * kDt60;
    f.predict(t, o);
    pose_update(f, Eigen::Vector2d(t, 0.5 * t), 1.0 + 2.0 * t, 1.0, o);
  }
  f.predict(31 * kDt60, o);
  const Vec6 x = f.state();
  const Mat6 P = f.covariance();
  f.update_position(Eigen::Vector2d(x(0) + 0.01, x(1) - 0.02), 1.0, o);
  EXPECT_NEAR(f.orientation(), x(2), 1e-12);
  EXPECT_NEAR(f.angular_velocity(), x(5), 1e-12);
  EXPECT_NEAR(f.covariance()(2, 2), P(2, 2), 1e-15);
  EXPECT_NEAR(f.covariance()(5, 5), P(5, 5), 1e-12);
  EXPECT_NEAR(f.covariance()(2, 5), P(2, 5), 1e-12);
  // The position did move towards the measurement, and shrank its variance.
  EXPECT_GT(f.position().x(), x(0));
  EXPECT_LT(f.position().y(), x(1));
  EXPECT_LT(f.covariance()(0, 0), P(0, 0));
}

TEST(RobotFilter, PositionOnlyUpdateMatchesScalarKalmanGain) {
  // Right after init: no cross terms, so each axis is a scalar Kalman
  // update: gain sp^2 / (sp^2 + sp^2 / w).
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.3, 0.0, o);
  f.update_position(Eigen::Vector2d(0.006, -0.003), 2.0, o);
  const double gain = 1.0 / (1.0 + 1.0 / 2.0);
  EXPECT_NEAR(f.position().x(), gain * 0.006, 1e-12);
  EXPECT_NEAR(f.position().y(), gain * -0.003, 1e-12);
  EXPECT_NEAR(f.covariance()(0, 0), (1.0 - gain) * 9e-6, 1e-18);
  EXPECT_NEAR(f.orientation(), 0.3, 1e-15);
}

TEST(RobotFilter, SpeedIsClamped) {
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, 0.0, o);
  f.predict(kDt60, o);
  pose_update(f, Eigen::Vector2d(1.0, 0.0), 0.0, 1.0, o);  // 60 m/s apparent
  EXPECT_NEAR(f.velocity().norm(), o.max_speed_m_s, 1e-9);
}

// A robot drives at 1 m/s along x and at t = 1 s is hit sideways (1.5 m/s
// at once), seen without noise every frame. Returns the sum of squared
// position errors over the 20 frames after the hit.
double squared_error_after_hit(const RobotFilterOptions& o) {
  RobotFilter f;
  f.init(Eigen::Vector2d::Zero(), 0.0, 0.0, o);
  double sum = 0.0;
  for (int k = 1; k <= 80; ++k) {
    const double t = k * kDt60;
    const double ts = std::max(t - 1.0, 0.0);
    const Eigen::Vector2d truth(1.0 * t, 1.5 * ts);
    f.predict(t, o);
    f.update_pose(f.innovation_pose(truth, 0.0, 1.0, o), o);
    if (t > 1.0) sum += (f.position() - truth).squaredNorm();
  }
  return sum;
}

TEST(RobotFilter, TheManoeuvreReUpdateFollowsAHitSooner) {
  RobotFilterOptions off;
  RobotFilterOptions on = off;
  on.manoeuvre_nis = 11.3;
  const double with = squared_error_after_hit(on), without = squared_error_after_hit(off);
  EXPECT_LT(with, 0.7 * without) << with << " vs " << without;
}

TEST(RobotFilterProperty, CovarianceStaysSymmetricPsd) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> u01(0.0, 1.0), angle(-10.0, 10.0);
  std::normal_distribution<double> n01(0.0, 1.0);
  RobotFilterOptions o;
  RobotFilter f;
  f.init(Eigen::Vector2d(1.0, -1.0), 0.0, 0.0, o);
  double t = 0.0;
  for (int step = 0; step < 1000; ++step) {
    const double r = u01(rng);
    const double w = 0.01 + 3.0 * u01(rng);
    const Eigen::Vector2d z = f.position() + (u01(rng) < 0.1 ? 0.3 : 0.005) * Eigen::Vector2d(n01(rng), n01(rng));
    if (r < 0.45) {
      t += (u01(rng) < 0.1) ? 0.5 * u01(rng) : 0.03 * u01(rng);
      f.predict(t, o);
    } else if (r < 0.85) {
      pose_update(f, z, angle(rng), w, o);  // any angle, wrapped or not
    } else {
      f.update_position(z, w, o);
    }
    SCOPED_TRACE(step);
    const Mat6& P = f.covariance();
    ASSERT_LE((P - P.transpose()).cwiseAbs().maxCoeff(), 1e-12 * P.cwiseAbs().maxCoeff()) << P;
    const auto eig = Eigen::SelfAdjointEigenSolver<Mat6>(P).eigenvalues();
    ASSERT_GE(eig.minCoeff(), -1e-12 * eig.cwiseAbs().maxCoeff()) << P;
    ASSERT_TRUE(f.state().allFinite());
    ASSERT_GE(f.orientation(), -kPi_);
    ASSERT_LT(f.orientation(), kPi_);
  }
}

}  // namespace
}  // namespace vigil
