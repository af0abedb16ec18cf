#include "vigil/filters/ballistic_filter.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>
#include <numbers>
#include <random>

namespace vigil {
namespace {

// A camera 2.5 m from the origin along `dir` (horizontal), looking at it.
PinholeCamera looking_at_origin(const Eigen::Vector3d& position) {
  PinholeCamera c;
  c.name = "c";
  c.width_px = 1280;
  c.height_px = 1024;
  c.K << 1100, 0, 640, 0, 1100, 512, 0, 0, 1;
  c.D = {-0.1, 0.02, 0.0, 0.0, 0.0};
  const Eigen::Vector3d target(0, 0, 1.0);
  const Eigen::Vector3d z = (target - position).normalized();  // optical axis
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                                      // image down
  c.R.row(0) = x.transpose();
  c.R.row(1) = y.transpose();
  c.R.row(2) = z.transpose();
  c.t = -c.R * position;
  return c;
}

TEST(BallisticFilter, FreeFlightIsExactWithoutDrag) {
  BallisticFilter f;
  const Eigen::Vector3d p0(0.1, -0.2, 1.0), v0(0.5, 0.3, 4.0);
  f.init(0.0, p0, Eigen::Matrix3d::Identity() * 1e-6, v0, 0.1);
  f.predict(0.37);
  const double t = 0.37;
  const Eigen::Vector3d g(0, 0, -9.81);
  EXPECT_LT((f.state().position() - (p0 + v0 * t + 0.5 * t * t * g)).norm(), 1e-12);
  EXPECT_LT((f.state().velocity() - (v0 + t * g)).norm(), 1e-12);
}

TEST(BallisticFilter, ZeroLengthPredictAndPeekChangeNothing) {
  BallisticFilter f;
  f.init(1.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-4,
         Eigen::Vector3d(1, 0, 2), 0.5);
  const BallisticState before = f.state();
  f.predict(1.0);
  f.predict(0.5);  // backwards: ignored
  const BallisticState peeked = f.peek(1.2);
  EXPECT_EQ(f.state().x, before.x);
  EXPECT_EQ(f.state().P, before.P);
  EXPECT_DOUBLE_EQ(peeked.t_s, 1.2);
  EXPECT_GT(peeked.P(2, 2), before.P(2, 2));  // uncertainty grows forward
}

TEST(BallisticFilter, DragSlowsTheBallAsTheOdeSays) {
  BallisticFilterOptions o;
  o.drag_per_m = 0.15;
  BallisticFilter f(o);
  const Eigen::Vector3d v0(6.0, 0.0, 3.0);
  f.init(0.0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-6, v0, 0.1);
  f.predict(0.5);
  // Reference: explicit Euler with a microsecond step (independent of RK4).
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = v0;
  const double h = 1e-6;
  for (int i = 0; i < 500000; ++i) {
    const Eigen::Vector3d a = o.gravity_m_s2 - o.drag_per_m * v.norm() * v;
    p += h * v;
    v += h * a;
  }
  EXPECT_LT((f.state().position() - p).norm(), 2e-5);
  EXPECT_LT((f.state().velocity() - v).norm(), 2e-5);
  EXPECT_LT(f.state().velocity().x(), 0.8 * v0.x());  // the drag did something
}

TEST(BallisticFilter, DragCovarianceFollowsTheLinearisedFlight) {
  // A small offset of the initial state must move the end state by F * offset,
  // with F the product the filter used; compare P's propagation with the
  // finite-difference transition.
  BallisticFilterOptions o;
  o.drag_per_m = 0.2;
  o.accel_sigma_m_s2 = 0.0;
  const Eigen::Vector3d p0(0, 0, 1), v0(3, 1, 5);
  const double dt = 0.1;
  kalman::Mat<6> F_fd;
  for (int j = 0; j < 6; ++j) {
    kalman::Vec<6> d = kalman::Vec<6>::Zero();
    d(j) = 1e-6;
    BallisticFilter a(o), b(o);
    a.init(0, p0 + d.head<3>(), Eigen::Matrix3d::Identity(), v0 + d.tail<3>(), 1);
    b.init(0, p0 - d.head<3>(), Eigen::Matrix3d::Identity(), v0 - d.tail<3>(), 1);
    a.predict(dt);
    b.predict(dt);
    F_fd.col(j) = (a.state().x - b.state().x) / 2e-6;
  }
  BallisticFilter f(o);
  f.init(0, p0, Eigen::Matrix3d::Identity() * 1e-4, v0, 1e-2);
  const kalman::Mat<6> P0 = f.state().P;
  f.predict(dt);
  const kalman::Mat<6> expected = F_fd * P0 * F_fd.transpose();
  EXPECT_LT((f.state().P - expected).norm() / expected.norm(), 1e-3);
}

TEST(BallisticFilter, ImpactWithAPaddleReversesTheApproachingVelocity) {
  BallisticFilterOptions o;
  o.restitution = 0.8;
  BallisticFilter f(o);
  f.init(0, Eigen::Vector3d(0, 0, 0.5), Eigen::Matrix3d::Identity() * 1e-6,
         Eigen::Vector3d(0.3, 0, -3.0), 0.05);
  f.apply_impact(StrikingBody{Eigen::Vector3d(0, 0, 0.45), Eigen::Vector3d(0, 0, 1.0)});
  // Relative normal velocity -4 becomes +3.2; paddle moves at +1.
  EXPECT_NEAR(f.state().velocity().z(), 1.0 + 3.2, 1e-12);
  EXPECT_NEAR(f.state().velocity().x(), 0.3, 1e-12);
  EXPECT_NEAR(std::sqrt(f.state().P(5, 5)), o.impact_velocity_sigma_m_s, 1e-12);
  // Without the body the mean stays, the velocity is uncertain again.
  f.apply_impact(std::nullopt);
  EXPECT_NEAR(f.state().velocity().z(), 4.2, 1e-12);
  EXPECT_NEAR(std::sqrt(f.state().P(5, 5)), o.unknown_impact_velocity_sigma_m_s, 1e-12);
}

// The held mode (IMM of flight and hand).
BallisticFilterOptions with_held_mode() {
  BallisticFilterOptions o;
  o.held.enabled = true;
  return o;
}

TEST(BallisticFilter, HeldModeTakesOverWhenAHandCatchesTheBall) {
  // A ball falls into a hand, which stops it from 4 m/s within 50 ms
  // (80 m/s^2, as the recorded catches do) and carries it down a little.
  // The ballistic model alone loses the ball at once (its gate fails);
  // with the held mode every centroid stays inside the gate and the mode
  // probability moves to held while the hand decelerates the ball.
  const PinholeCamera left = looking_at_origin({-1.0, -2.5, 1.2});
  const PinholeCamera right = looking_at_origin({1.0, -2.5, 1.2});
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.04;
  const Eigen::Vector3d g(0, 0, -9.81), p0(0.1, 0.0, 1.6), v0(0.2, 0.0, 0.0);
  const double t_catch = 0.35;  // falling at 3.4 m/s by then
  const Eigen::Vector3d p_c = p0 + v0 * t_catch + 0.5 * t_catch * t_catch * g, v_c = v0 + t_catch * g;
  const Eigen::Vector3d decel = -v_c / 0.05;
  auto truth = [&](double t) -> Eigen::Vector3d {
    if (t <= t_catch) return p0 + v0 * t + 0.5 * t * t * g;
    const double s = std::min(t - t_catch, 0.05);
    return p_c + v_c * s + 0.5 * s * s * decel;
  };
  for (const bool held : {true, false}) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 0.2);
    BallisticFilterOptions o;
    o.held.enabled = held;
    // The pure union of the models' gates. (StereoTracker gates with the
    // held model only once it is 5 % likely, against balls crossing in
    // flight, and takes a catch's first fields for an impact instead.)
    o.held.gate_min_probability = 0.0;
    BallisticFilter f(o);
    f.init(0.0, p0, Eigen::Matrix3d::Identity() * 1e-4, v0, 0.5);
    int gated_out = 0;
    double most_held = 0.0, least_held_in_flight = 1.0;
    for (int k = 1; k <= 36; ++k) {
      const double t = k / 60.0;
      f.predict(t);
      for (const PinholeCamera* cam : {&left, &right}) {
        const Eigen::Vector2d z = *cam->project(truth(t)) + Eigen::Vector2d(noise(rng), noise(rng));
        const auto in = f.pixel_innovation(*cam, z, R);
        ASSERT_TRUE(in.has_value());
        if (in->nis > 13.8) {  // the tracker's gate: the ball would be missed
          ++gated_out;
          continue;
        }
        f.apply_pixel_update(*cam, z, R, *in);
      }
      if (t > t_catch) most_held = std::max(most_held, f.held_probability());
      if (k > 6 && t <= t_catch) least_held_in_flight = std::min(least_held_in_flight, 1.0 - f.held_probability());
    }
    if (held) {
      EXPECT_EQ(gated_out, 0);
      EXPECT_GT(most_held, 0.9);
      EXPECT_GT(least_held_in_flight, 0.8);  // in flight the ballistic mode wins
      EXPECT_LT((f.state().position() - truth(0.6)).norm(), 0.01);
    } else {
      EXPECT_GT(gated_out, 10);
    }
  }
}

TEST(BallisticFilter, HeldModelVelocityStaysBoundedAndModesDoNotMix) {
  // Alone (mode switches practically never happen), the held model's
  // velocity variance settles at q tau / 2 (a hand's reach), where a
  // constant-velocity model's would grow without bound; and the ballistic
  // model stays exact free flight.
  BallisticFilterOptions o = with_held_mode();
  o.held.mean_flight_s = o.held.mean_held_s = 1e12;
  o.held.initial_held_probability = 0.5;
  BallisticFilter f(o);
  const Eigen::Vector3d p0(0, 0, 1), v0(0.5, 0, 3);
  f.init(0.0, p0, Eigen::Matrix3d::Identity() * 1e-6, v0, 0.01);
  f.predict(5.0);
  const double q = o.held.accel_sigma_m_s2 * o.held.accel_sigma_m_s2, tau = o.held.velocity_time_constant_s;
  EXPECT_NEAR(f.model_state(1).P(3, 3), q * tau / 2.0, 1e-6 * q * tau);
  EXPECT_LT(f.model_state(1).velocity().norm(), 1e-6);  // a held ball comes to rest
  EXPECT_NEAR(f.model_state(1).position().x(), p0.x() + v0.x() * tau, 1e-6);
  const Eigen::Vector3d free = p0 + v0 * 5.0 + 12.5 * o.gravity_m_s2;
  EXPECT_LT((f.model_state(0).position() - free).norm(), 1e-9);
  EXPECT_NEAR(f.held_probability(), 0.5, 1e-9);
  // The estimate is the moment-matched mixture of the two.
  EXPECT_LT((f.state().position() - 0.5 * (f.model_state(0).position() + f.model_state(1).position())).norm(), 1e-9);
  // predict_in_flight: no switching, the held model takes the flight.
  f.predict_in_flight(5.5);
  EXPECT_LT((f.model_state(1).x - f.model_state(0).x).norm(), 1e-12);
  EXPECT_NEAR(f.held_probability(), 0.5, 1e-12);
  // Without the held mode there is one model.
  BallisticFilter plain;
  plain.init(0.0, p0, Eigen::Matrix3d::Identity() * 1e-6, v0, 0.01);
  EXPECT_EQ(plain.held_probability(), 0.0);
}

TEST(BallisticFilter, ModeTransitionsFollowTheMarkovChain) {
  // With no measurements the mode probability relaxes to the chain's
  // stationary share mean_held / (mean_flight + mean_held), at rate
  // 1 / mean_flight + 1 / mean_held.
  BallisticFilterOptions o = with_held_mode();
  o.held.initial_held_probability = 0.0;
  o.held.min_probability = 0.0;
  BallisticFilter f(o);
  f.init(0.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-4, Eigen::Vector3d::Zero(), 0.1);
  const double rate = 1.0 / o.held.mean_flight_s + 1.0 / o.held.mean_held_s;
  const double stationary = o.held.mean_held_s / (o.held.mean_flight_s + o.held.mean_held_s);
  for (int k = 1; k <= 30; ++k) f.predict(k / 60.0);  // many small steps compose
  EXPECT_NEAR(f.held_probability(), stationary * (1.0 - std::exp(-rate * 0.5)), 1e-12);
}

TEST(BallisticFilter, PixelUpdatesFromTwoCamerasAreConsistent) {
  // Seeded throws seen at 60 Hz by two cameras with 0.3 px noise; the
  // normalised estimation error squared (NEES) of the 6-state must average
  // near 6 when the filter's covariance is honest.
  const PinholeCamera left = looking_at_origin({-1.0, -2.5, 1.2});
  const PinholeCamera right = looking_at_origin({1.0, -2.5, 1.2});
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.09;
  BallisticFilterOptions o;
  // The truth is exactly ballistic, so the filter must assume (almost) no
  // process noise: any q it assumes that the truth lacks makes its
  // covariance larger than its errors and the NEES low.
  o.accel_sigma_m_s2 = 1e-3;
  double nees_sum = 0;
  int nees_n = 0;
  double final_error_m = 0;
  for (int run = 0; run < 200; ++run) {
    const Eigen::Vector3d p0(0.0, 0.0, 0.8);
    const Eigen::Vector3d v0(0.2 * (run % 5 - 2), 0.1, 4.0 + 0.01 * run);
    BallisticFilter f(o);
    f.init(0.0, p0 + Eigen::Vector3d(0.01, -0.01, 0.005), Eigen::Matrix3d::Identity() * 1e-4,
           Eigen::Vector3d(0, 0, 3.5), 2.0);
    for (int k = 1; k <= 40; ++k) {
      const double t = k / 60.0;
      const Eigen::Vector3d p = p0 + v0 * t + 0.5 * t * t * o.gravity_m_s2;
      const Eigen::Vector3d v = v0 + t * o.gravity_m_s2;
      f.predict(t);
      for (const PinholeCamera* cam : {&left, &right}) {
        const Eigen::Vector2d z = *cam->project(p) + Eigen::Vector2d(noise(rng), noise(rng));
        const auto in = f.pixel_innovation(*cam, z, R);
        ASSERT_TRUE(in.has_value());
        f.apply_pixel_update(*cam, R, *in);
      }
      if (k > 10) {
        kalman::Vec<6> e;
        e << f.state().position() - p, f.state().velocity() - v;
        nees_sum += e.dot(f.state().P.ldlt().solve(e));
        ++nees_n;
      }
      if (k == 40) final_error_m += (f.state().position() - p).norm() / 200.0;
    }
  }
  const double nees = nees_sum / nees_n;
  EXPECT_GT(nees, 4.5);
  EXPECT_LT(nees, 8.0);
  EXPECT_LT(final_error_m, 0.002);
}

}  // namespace
}  // namespace vigil
