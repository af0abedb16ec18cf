#include "vigil/ssl/filters/ball_motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vigil {
namespace {

// Default model: acc_slide = -3, acc_roll = -0.26, k_switch = 0.64. The
// tests below write these numbers out so the expectations do not depend on
// the struct's defaults staying the same.
BallModelStraightTwoPhase model(double slide = -3.0, double roll = -0.26, double k_switch = 0.64) {
  BallModelStraightTwoPhase m;
  m.acc_slide_m_s2 = slide;
  m.acc_roll_m_s2 = roll;
  m.k_switch = k_switch;
  return m;
}

// Distance and speed of a constant-deceleration phase after time t, by the
// textbook formulas s = s0 + a t, d = s0 t + a t^2 / 2.
double phase_distance(double s0, double a, double t) { return s0 * t + 0.5 * a * t * t; }

void expect_vec_near(const Eigen::Vector2d& got, const Eigen::Vector2d& want, double tol) {
  EXPECT_NEAR(got.x(), want.x(), tol) << "got " << got.transpose() << ", want " << want.transpose();
  EXPECT_NEAR(got.y(), want.y(), tol) << "got " << got.transpose() << ", want " << want.transpose();
}

TEST(BallMotion, ZeroOrNegativeDtChangesNothing) {
  const Eigen::Vector2d p(1.0, -2.0), v(0.3, 0.4);
  for (double dt : {0.0, -0.5}) {
    const BallMotion m = advance_ball(p, v, dt, model(), 1.0);
    EXPECT_EQ(m.p_m, p);
    EXPECT_EQ(m.v_m_s, v);
  }
}

TEST(BallMotion, BallAtRestStaysAtRest) {
  const Eigen::Vector2d p(0.5, 0.5);
  const BallMotion m = advance_ball(p, Eigen::Vector2d::Zero(), 3.0, model(), 2.0);
  EXPECT_EQ(m.p_m, p);
  EXPECT_EQ(m.v_m_s, Eigen::Vector2d::Zero());
}

TEST(BallMotion, RollingBelowSwitchSpeedUsesAccRoll) {
  // s = 1.0 <= 0.64 * 2.0 = 1.28: rolling from the start.
  const Eigen::Vector2d p0(-1.0, 2.0);
  const Eigen::Vector2d u = Eigen::Vector2d(3.0, -4.0) / 5.0;
  const double s0 = 1.0, t = 0.8;
  const BallMotion m = advance_ball(p0, s0 * u, t, model(), 2.0);
  const double s_want = s0 - 0.26 * t;  // 0.792
  expect_vec_near(m.v_m_s, s_want * u, 1e-12);
  expect_vec_near(m.p_m, p0 + phase_distance(s0, -0.26, t) * u, 1e-12);
}

TEST(BallMotion, SlidingAboveSwitchSpeedUsesAccSlide) {
  // s_kick = s0 = 4: slides until 0.64 * 4 = 2.56 m/s, i.e. for
  // (4 - 2.56) / 3 = 0.48 s.
  const Eigen::Vector2d p0(0.0, 0.0), u(0.0, 1.0);
  const BallMotion m = advance_ball(p0, 4.0 * u, 0.3, model(), 4.0);
  EXPECT_NEAR(m.v_m_s.y(), 4.0 - 3.0 * 0.3, 1e-12);                 // 3.1
  EXPECT_NEAR(m.p_m.y(), 4.0 * 0.3 - 0.5 * 3.0 * 0.09, 1e-12);      // 1.065
  EXPECT_EQ(m.p_m.x(), 0.0);
  EXPECT_EQ(m.v_m_s.x(), 0.0);
}

TEST(BallMotion, SlideToRollSwitchAtKSwitchTimesKickSpeed) {
  const double s_kick = 4.0;
  const double s_switch = 0.64 * s_kick;                  // 2.56 m/s
  const double t_switch = (s_kick - s_switch) / 3.0;      // 0.48 s
  const double d_switch = (s_kick * s_kick - s_switch * s_switch) / (2.0 * 3.0);  // 1.5744 m
  const Eigen::Vector2d p0(1.0, 1.0), u(1.0, 0.0);

  // Exactly at the switch.
  BallMotion m = advance_ball(p0, s_kick * u, t_switch, model(), s_kick);
  EXPECT_NEAR(m.v_m_s.x(), s_switch, 1e-12);
  EXPECT_NEAR(m.p_m.x() - p0.x(), d_switch, 1e-12);

  // Just before: still decelerating at -3; just after: at -0.26.
  const double eps = 1e-3;
  const double s_before = advance_ball(p0, s_kick * u, t_switch - eps, model(), s_kick).v_m_s.x();
  const double s_after = advance_ball(p0, s_kick * u, t_switch + eps, model(), s_kick).v_m_s.x();
  EXPECT_NEAR(s_before, s_switch + 3.0 * eps, 1e-12);
  EXPECT_NEAR(s_after, s_switch - 0.26 * eps, 1e-12);

  // One second after the kick: 0.48 s sliding then 0.52 s rolling.
  m = advance_ball(p0, s_kick * u, 1.0, model(), s_kick);
  EXPECT_NEAR(m.v_m_s.x(), s_switch - 0.26 * 0.52, 1e-12);  // 2.4248
  EXPECT_NEAR(m.p_m.x() - p0.x(), d_switch + phase_distance(s_switch, -0.26, 0.52), 1e-12);  // 2.870448
}

TEST(BallMotion, KSwitchUsesKickSpeedNotCurrentSpeed) {
  // The same ball at 2 m/s slides if it was kicked at 2.5 m/s (switch 1.6)
  // and rolls if it was kicked at 3.5 m/s (switch 2.24).
  const Eigen::Vector2d p0 = Eigen::Vector2d::Zero(), v(2.0, 0.0);
  EXPECT_NEAR(advance_ball(p0, v, 0.1, model(), 2.5).v_m_s.x(), 2.0 - 0.3, 1e-12);
  EXPECT_NEAR(advance_ball(p0, v, 0.1, model(), 3.5).v_m_s.x(), 2.0 - 0.026, 1e-12);
}

TEST(BallMotion, KickSpeedZeroMeansRollingOnly) {
  // ball_motion.h: "pass 0 to use rolling only".
  const Eigen::Vector2d p0 = Eigen::Vector2d::Zero(), u(0.6, 0.8);
  const double s0 = 2.0, t = 1.5;
  const BallMotion m = advance_ball(p0, s0 * u, t, model(), 0.0);
  expect_vec_near(m.v_m_s, (s0 - 0.26 * t) * u, 1e-12);
  expect_vec_near(m.p_m, phase_distance(s0, -0.26, t) * u, 1e-12);
}

TEST(BallMotion, BallStopsAndStays) {
  // Kicked at 3 m/s: slides 0.36 s to 1.92 m/s, then rolls 1.92 / 0.26 s.
  const Eigen::Vector2d p0(-2.0, 1.0), u = Eigen::Vector2d(1.0, 1.0).normalized();
  const double s0 = 3.0;
  const double t_slide = (s0 - 0.64 * s0) / 3.0;
  const double t_roll = 0.64 * s0 / 0.26;
  const double d_total = (s0 * s0 - 1.92 * 1.92) / 6.0 + 1.92 * 1.92 / 0.52;
  const Eigen::Vector2d p_rest = p0 + d_total * u;
  for (double t : {t_slide + t_roll + 1e-6, t_slide + t_roll + 0.5, 100.0}) {
    SCOPED_TRACE(t);
    const BallMotion m = advance_ball(p0, s0 * u, t, model(), s0);
    EXPECT_EQ(m.v_m_s, Eigen::Vector2d::Zero());
    expect_vec_near(m.p_m, p_rest, 1e-9);
    // And once at rest it stays there.
    const BallMotion later = advance_ball(m.p_m, m.v_m_s, 5.0, model(), s0);
    EXPECT_EQ(later.p_m, m.p_m);
    EXPECT_EQ(later.v_m_s, Eigen::Vector2d::Zero());
  }
  const BallStop stop = ball_stop(p0, s0 * u, model(), s0);
  EXPECT_NEAR(stop.t_s, t_slide + t_roll, 1e-9);
  expect_vec_near(stop.p_m, p_rest, 1e-9);
}

TEST(BallMotion, BallStopClosedFormForPureRolling) {
  // Rolling only (no kick speed, or already below the switch speed): the
  // ball stops after s / |a| seconds, s^2 / (2 |a|) metres further on.
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> speed(0.05, 6.0), angle(-3.14159, 3.14159), coord(-4.0, 4.0),
      roll(-1.0, -0.05);
  for (int i = 0; i < 200; ++i) {
    const double s = speed(rng), a = roll(rng), phi = angle(rng);
    const Eigen::Vector2d p0(coord(rng), coord(rng)), u(std::cos(phi), std::sin(phi));
    const double s_kick = (i % 2 == 0) ? 0.0 : s / 0.64 + 0.1;  // both ways of rolling
    SCOPED_TRACE(::testing::Message() << "s=" << s << " a=" << a << " s_kick=" << s_kick);
    const BallStop stop = ball_stop(p0, s * u, model(-3.0, a), s_kick);
    EXPECT_NEAR(stop.t_s, s / -a, 1e-9);
    expect_vec_near(stop.p_m, p0 + s * s / (2.0 * -a) * u, 1e-9);
  }
}

TEST(BallMotion, BallStopOfBallAtRest) {
  const Eigen::Vector2d p(2.0, 3.0);
  const BallStop stop = ball_stop(p, Eigen::Vector2d::Zero(), model(), 1.0);
  EXPECT_EQ(stop.p_m, p);
  EXPECT_EQ(stop.t_s, 0.0);
}

// Random kicks: speed up to 6.5 m/s, kick speed at or above the speed (a
// ball never speeds up without a kick), random model parameters.
struct RandomBall {
  Eigen::Vector2d p, v;
  double s_kick;
  BallModelStraightTwoPhase m;
};
RandomBall random_ball(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double s = 6.5 * u01(rng), phi = 6.283185307179586 * u01(rng);
  RandomBall b;
  b.p = Eigen::Vector2d(12.0 * u01(rng) - 6.0, 9.0 * u01(rng) - 4.5);
  b.v = s * Eigen::Vector2d(std::cos(phi), std::sin(phi));
  b.s_kick = u01(rng) < 0.2 ? 0.0 : s * (1.0 + u01(rng));
  b.m = model(-5.0 + 4.0 * u01(rng), -0.6 + 0.5 * u01(rng), 0.4 + 0.5 * u01(rng));
  return b;
}

TEST(BallMotionProperty, SplitPredictionEqualsOnePrediction) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> dt(0.0, 2.0);
  for (int i = 0; i < 2000; ++i) {
    const RandomBall b = random_ball(rng);
    const double dt1 = dt(rng), dt2 = dt(rng);
    const BallMotion once = advance_ball(b.p, b.v, dt1 + dt2, b.m, b.s_kick);
    const BallMotion first = advance_ball(b.p, b.v, dt1, b.m, b.s_kick);
    const BallMotion twice = advance_ball(first.p_m, first.v_m_s, dt2, b.m, b.s_kick);
    SCOPED_TRACE(::testing::Message() << "i=" << i << " v=" << b.v.transpose() << " s_kick=" << b.s_kick
                                    << " dt1=" << dt1 << " dt2=" << dt2);
    expect_vec_near(twice.p_m, once.p_m, 1e-9);
    expect_vec_near(twice.v_m_s, once.v_m_s, 1e-9);
  }
}

TEST(BallMotionProperty, ManySmallStepsEqualOneLargeStep) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 100; ++i) {
    const RandomBall b = random_ball(rng);
    BallMotion m{b.p, b.v};
    for (int k = 0; k < 600; ++k) m = advance_ball(m.p_m, m.v_m_s, 1.0 / 60, b.m, b.s_kick);
    const BallMotion once = advance_ball(b.p, b.v, 10.0, b.m, b.s_kick);
    expect_vec_near(m.p_m, once.p_m, 1e-8);
    expect_vec_near(m.v_m_s, once.v_m_s, 1e-8);
  }
}

TEST(BallMotionProperty, DirectionNeverChangesAndSpeedNeverGrows) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> dt(0.0, 5.0);
  for (int i = 0; i < 2000; ++i) {
    const RandomBall b = random_ball(rng);
    if (b.v.norm() < 1e-3) continue;
    const Eigen::Vector2d u = b.v.normalized();
    const BallMotion m = advance_ball(b.p, b.v, dt(rng), b.m, b.s_kick);
    const Eigen::Vector2d d = m.p_m - b.p;
    // Velocity and displacement stay on the line, pointing forwards.
    EXPECT_NEAR(u.x() * m.v_m_s.y() - u.y() * m.v_m_s.x(), 0.0, 1e-12);
    EXPECT_GE(u.dot(m.v_m_s), 0.0);
    EXPECT_NEAR(u.x() * d.y() - u.y() * d.x(), 0.0, 1e-9);
    EXPECT_GE(u.dot(d), 0.0);
    EXPECT_LE(m.v_m_s.norm(), b.v.norm() + 1e-12);
    // Never further than the stop point.
    EXPECT_LE(d.norm(), (ball_stop(b.p, b.v, b.m, b.s_kick).p_m - b.p).norm() + 1e-9);
  }
}

}  // namespace
}  // namespace vigil
