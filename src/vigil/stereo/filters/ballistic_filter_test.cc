#include "vigil/stereo/filters/ballistic_filter.h"

#include "vigil/stereo/cameras/camera_rig.h"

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
  // The covariance goes through the restitution map (vz scaled by -e),
  // plus the restitution's and the residual's uncertainty; x is kept.
  const double approach = 4.0, prior = 0.05;
  EXPECT_NEAR(f.state().P(5, 5),
              0.64 * prior * prior + std::pow(o.restitution_sigma * approach, 2) +
                  std::pow(o.impact_velocity_sigma_m_s, 2),
              1e-12);
  EXPECT_NEAR(f.state().P(3, 3), prior * prior + std::pow(o.impact_velocity_sigma_m_s, 2), 1e-12);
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

// A hand holds a ball still, then throws it: a push of 30 m/s^2 upwards for
// 0.14 s (the renders' hands), then free flight. The random-acceleration
// hand model predicts each field of the push from the ball's velocity
// alone, 4 mm short and more; the constant-acceleration model learns the
// push within a few fields and predicts it to a fraction of that, so that
// the held model, not a flight model, explains the throw.
TEST(BallisticFilter, AcceleratingHandModelPredictsAThrowsPush) {
  const PinholeCamera left = looking_at_origin({-1.0, -2.5, 1.2});
  const PinholeCamera right = looking_at_origin({1.0, -2.5, 1.2});
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.04;
  const Eigen::Vector3d p0(0.05, 0.0, 0.8), push(0.0, 0.0, 30.0), g(0, 0, -9.81);
  const double t_push = 0.3, push_s = 0.14;
  auto truth = [&](double t) -> Eigen::Vector3d {
    if (t <= t_push) return p0;
    const double s = std::min(t - t_push, push_s);
    const Eigen::Vector3d p_r = p0 + 0.5 * s * s * push;
    if (t <= t_push + push_s) return p_r;
    const double f = t - t_push - push_s;
    return p_r + push * push_s * f + 0.5 * f * f * g;
  };
  struct Run {
    double push_prediction_error_m = 0.0;  // RMS over the push's last 5 fields
    double held_during_push = 1.0;         // least held probability then
    Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  };
  auto run = [&](double jerk) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> noise(0.0, 0.2);
    BallisticFilterOptions o;
    o.held.enabled = true;
    o.held.jerk_sigma_m_s3 = jerk;
    o.held.gate_min_probability = 0.0;
    BallisticFilter f(o);
    f.init(0.0, p0, Eigen::Matrix3d::Identity() * 1e-6, Eigen::Vector3d::Zero(), 0.1);
    Run r;
    double sq = 0.0;
    int n = 0;
    for (int k = 1; k <= 27; ++k) {
      const double t = k / 60.0;
      f.predict(t);
      const bool late_push = t > t_push + push_s - 5.0 / 60.0 && t <= t_push + push_s;
      if (late_push) sq += (f.state().position() - truth(t)).squaredNorm(), ++n;
      for (const PinholeCamera* cam : {&left, &right}) {
        const Eigen::Vector2d z = *cam->project(truth(t)) + Eigen::Vector2d(noise(rng), noise(rng));
        const auto in = f.pixel_innovation(*cam, z, R);
        EXPECT_TRUE(in.has_value());
        if (in) f.apply_pixel_update(*cam, z, R, *in);
      }
      if (late_push) r.held_during_push = std::min(r.held_during_push, f.held_probability());
      if (t <= t_push + push_s) r.acceleration = f.held_acceleration();
      EXPECT_TRUE(f.state().x.allFinite());
    }
    r.push_prediction_error_m = std::sqrt(sq / n);
    return r;
  };
  const Run random = run(0.0), accelerating = run(100.0);
  std::printf("throw's push, one field ahead: constant acceleration %.2f mm (held %.2f, a_z %.1f m/s^2), "
              "random acceleration %.2f mm (held %.2f)\n",
              1e3 * accelerating.push_prediction_error_m, accelerating.held_during_push,
              accelerating.acceleration.z(), 1e3 * random.push_prediction_error_m, random.held_during_push);
  EXPECT_GT(random.push_prediction_error_m, 0.003);
  EXPECT_LT(accelerating.push_prediction_error_m, 0.25 * random.push_prediction_error_m);
  EXPECT_GT(accelerating.held_during_push, 0.9);
  EXPECT_NEAR(accelerating.acceleration.z(), push.z(), 5.0);
  // Sideways the estimate is noise: 8 fields of 0.5 mm depth noise fix an
  // acceleration to several m/s^2.
  EXPECT_LT(accelerating.acceleration.head<2>().norm(), 10.0);
  // Without the constant-acceleration model there is no acceleration state.
  EXPECT_EQ(random.acceleration, Eigen::Vector3d::Zero());
}

// A flight seen by two cameras at 60 Hz with 0.15 px centroid noise, with an
// optional unmodelled sideways acceleration (a spinning ball's Magnus force).
// Returns the position RMSE over the flight's second half and the quiet
// mode's final probability.
struct QuietRun {
  double rmse_m = 0.0, quiet_probability = 0.0;
};
QuietRun fly(bool quiet_mode, double sideways_m_s2) {
  const PinholeCamera left = looking_at_origin({-1.0, -2.5, 1.2});
  const PinholeCamera right = looking_at_origin({1.0, -2.5, 1.2});
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.15 * 0.15;
  const Eigen::Vector3d a = Eigen::Vector3d(0, 0, -9.81) + Eigen::Vector3d(sideways_m_s2, 0, 0);
  const Eigen::Vector3d p0(-0.2, 0.0, 0.5), v0(0.3, 0.0, 4.9);
  auto truth = [&](double t) { return Eigen::Vector3d(p0 + v0 * t + 0.5 * t * t * a); };
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.15);
  BallisticFilterOptions o;
  o.quiet.enabled = quiet_mode;
  BallisticFilter f(o);
  f.init(0.0, p0, Eigen::Matrix3d::Identity() * 1e-6, v0, 0.05);
  double sq = 0.0;
  int n = 0;
  for (int k = 1; k <= 60; ++k) {
    const double t = k / 60.0;
    f.predict(t);
    for (const PinholeCamera* cam : {&left, &right}) {
      const Eigen::Vector2d z = *cam->project(truth(t)) + Eigen::Vector2d(noise(rng), noise(rng));
      const auto in = f.pixel_innovation(*cam, z, R);
      if (in) f.apply_pixel_update(*cam, z, R, *in);
    }
    if (k > 30) sq += (f.state().position() - truth(t)).squaredNorm(), ++n;
  }
  return {std::sqrt(sq / n), f.quiet_probability()};
}

TEST(BallisticFilter, QuietModeAveragesAFlightThatObeysTheModelAndStepsAsideForOneThatDoesNot) {
  const QuietRun plain = fly(false, 0.0), quiet = fly(true, 0.0);
  const QuietRun plain_spin = fly(false, 1.5), quiet_spin = fly(true, 1.5);
  std::printf("quiet mode: obeying flight %.3f mm (plain %.3f), quiet %.2f; spinning %.3f mm (plain %.3f), "
              "quiet %.2f\n",
              1e3 * quiet.rmse_m, 1e3 * plain.rmse_m, quiet.quiet_probability, 1e3 * quiet_spin.rmse_m,
              1e3 * plain_spin.rmse_m, quiet_spin.quiet_probability);
  EXPECT_EQ(plain.quiet_probability, 0.0);
  EXPECT_GT(quiet.quiet_probability, 0.5);
  EXPECT_LT(quiet.rmse_m, 0.85 * plain.rmse_m);
  EXPECT_LT(quiet_spin.quiet_probability, 0.5);
  EXPECT_LT(quiet_spin.rmse_m, 1.15 * plain_spin.rmse_m);
}

TEST(BallisticFilter, ThreeModesMixAndStayNormalised) {
  BallisticFilterOptions o;
  o.held.enabled = true;
  o.quiet.enabled = true;
  BallisticFilter f(o);
  ASSERT_EQ(f.modes(), 3);
  EXPECT_EQ(f.held_mode(), 1);
  EXPECT_EQ(f.quiet_mode(), 2);
  f.init(0.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-6, Eigen::Vector3d(0, 0, 3), 0.1);
  // With no measurements the chain runs to its stationary distribution:
  // flight <-> quiet, both caught at 1 / mean_flight, thrown (into ordinary
  // flight) at 1 / mean_held.
  f.predict(60.0);
  const double held = f.held_probability(), quiet = f.quiet_probability();
  const double flight = 1.0 - held - quiet;
  const double to_quiet = 1.0 / o.quiet.mean_disturbed_s, to_flight = 1.0 / o.quiet.mean_quiet_s;
  const double catches = 1.0 / o.held.mean_flight_s, throws = 1.0 / o.held.mean_held_s;
  // Balance: in = out for every mode of the stationary chain.
  EXPECT_NEAR(held * throws, (flight + quiet) * catches, 1e-6);
  EXPECT_NEAR(quiet * (to_flight + catches), flight * to_quiet, 1e-6);
  double sum = 0.0;
  for (int j = 0; j < 3; ++j) {
    EXPECT_GE(f.mode_probability(j), 0.0);
    sum += f.mode_probability(j);
  }
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_NEAR(f.mode_probability(0), flight, 1e-12);
  // Over a short step from there the chain moves as its rates say (first
  // order): the stationary point stays put, a point off it moves towards it.
  BallisticFilter g(o);
  g.init(0.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-6, Eigen::Vector3d(0, 0, 3), 0.1);
  const double q0 = g.quiet_probability(), h0 = g.held_probability(), f0 = 1.0 - q0 - h0;
  const double dt = 1e-4;
  g.predict(dt);
  EXPECT_NEAR(g.quiet_probability() - q0, dt * (f0 * to_quiet - q0 * (to_flight + catches)), 1e-8);
  EXPECT_NEAR(g.held_probability() - h0, dt * ((f0 + q0) * catches - h0 * throws), 1e-8);
  // The mixture is the models' moment-matched average.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int j = 0; j < 3; ++j) {
    const double mu = j == 0 ? flight : j == 1 ? held : quiet;
    mean += mu * f.model_state(j).position();
  }
  EXPECT_LT((f.state().position() - mean).norm(), 1e-9);
}

// The windows' state is the mixture of the models that gate: without the
// held model while it is too unlikely to gate, the whole mixture once it is.
TEST(BallisticFilter, WindowStateLeavesOutAModelThatDoesNotGate) {
  BallisticFilterOptions o;
  o.held.enabled = true;
  o.quiet.enabled = true;
  BallisticFilter f(o);
  f.init(0.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-6, Eigen::Vector3d(0, 0, 3), 0.01);
  // A flight measured for a while: the held model falls to a few percent.
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-8;
  for (int k = 1; k <= 30; ++k) {
    const double t = k / 60.0;
    f.predict(t);
    const Eigen::Vector3d z(0, 0, 1 + 3 * t - 0.5 * 9.81 * t * t);
    f.apply_position_update(z, R, f.position_innovation(z, R));
  }
  f.predict(31 / 60.0);
  ASSERT_LT(f.held_probability(), o.held.gate_min_probability);
  ASSERT_GT(f.held_probability(), 0.0);
  const BallisticState w = f.window_state(), all = f.state();
  // The held model's spread is left out: a far smaller window.
  EXPECT_LT(w.position_covariance().trace(), 0.5 * all.position_covariance().trace());
  // What is left is the flight models' own mixture.
  const double flight = f.mode_probability(0), quiet = f.quiet_probability();
  const Eigen::Vector3d mean =
      (flight * f.model_state(0).position() + quiet * f.model_state(f.quiet_mode()).position()) / (flight + quiet);
  EXPECT_LT((w.position() - mean).norm(), 1e-12);
  // Once the held model gates, the windows cover the whole mixture.
  BallisticFilterOptions gating = o;
  gating.held.gate_min_probability = 0.0;
  BallisticFilter g(gating);
  g.init(0.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-6, Eigen::Vector3d(0, 0, 3), 0.01);
  g.predict(0.1);
  EXPECT_EQ(g.window_state().x, g.state().x);
  EXPECT_EQ(g.window_state().P, g.state().P);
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


TEST(BallisticFilter, WidenVelocityAddsOnlyToTheVelocityCovariance) {
  for (const bool held : {false, true}) {
    BallisticFilterOptions o;
    o.held.enabled = held;
    BallisticFilter f(o);
    f.init(0.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-6, Eigen::Vector3d(0, 0, 2), 0.1);
    f.predict(0.1);  // correlates position and velocity
    const BallisticState before = f.state();
    f.widen_velocity(0.5);
    EXPECT_TRUE(f.state().x.isApprox(before.x));
    const kalman::Mat<6> added = f.state().P - before.P;
    EXPECT_LT(added.topRows<3>().norm(), 1e-15);
    EXPECT_LT((added.bottomRightCorner<3, 3>() - 0.25 * Eigen::Matrix3d::Identity()).norm(), 1e-12);
  }
}

// The exposure average of a V-shaped path, by brute force.
Eigen::Vector3d average_of_v_path(double t_mid, double e, double t_impact, const Eigen::Vector3d& p_impact,
                                  const Eigen::Vector3d& v1, const Eigen::Vector3d& v2) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double t = t_mid - 0.5 * e + (i + 0.5) * e / n;
    sum += p_impact + (t < t_impact ? v1 : v2) * (t - t_impact);
  }
  return sum / n;
}

TEST(BallisticFilter, ExposureModelIsTheAverageOfTheBentPath) {
  const double e = 0.004;
  const Eigen::Vector3d p_i(0.1, 0.0, 0.4), v1(0.2, 0.1, -4.0), v2(-0.1, 0.05, 3.5);
  for (const double d : {-0.0015, -0.0002, 0.0, 0.0007, 0.0019}) {
    const double t_mid = 1.0, t_i = t_mid + d;
    const ExposureModel m = exposure_model_for_impact(t_mid, e, t_i, v1, v2);
    // The state at mid-exposure is on the side of the impact it lies on.
    const bool after = t_i <= t_mid;
    const Eigen::Vector3d v = after ? v2 : v1;
    const Eigen::Vector3d p = p_i + v * (t_mid - t_i);
    const Eigen::Vector3d seen = p + m.velocity_gain_s * v + m.offset_m;
    SCOPED_TRACE(d);
    EXPECT_LT((seen - average_of_v_path(t_mid, e, t_i, p_i, v1, v2)).norm(), 1e-6);
    EXPECT_NEAR(m.sigma_m, (v2 - v1).norm() * e / 16.0, 1e-15);
  }
  // Outside the exposure nothing changes.
  EXPECT_TRUE(exposure_model_for_impact(1.0, e, 1.0021, v1, v2).trivial());
  EXPECT_TRUE(exposure_model_for_impact(1.0, 0.0, 1.0, v1, v2).trivial());
}

// A ball batted by a paddle, seen by two cameras at 60 Hz with 0.15 px noise,
// the impact 0.5 ms after one field's mid-exposure: that image is the average
// of a V. The observer (low process noise, the impact's restitution map
// carrying the covariance, the exposure model) must average the noise down
// where a naive one (0.5 m/s^2, the velocity reset to 0.6 m/s at the
// impact, the image taken for the mid-exposure position) follows the raw
// measurements. Scored from the impact on.
double batted_flight_rmse_m(bool new_observer, double* raw_rmse_m) {
  const PinholeCamera left = looking_at_origin({-1.0, -2.5, 1.2});
  const PinholeCamera right = looking_at_origin({1.0, -2.5, 1.2});
  const double e = 0.004, field = 1.0 / 60.0, t_i = 20 * field + 0.0005;
  const Eigen::Vector3d p_i(0.05, 0.0, 0.5), v1(0.1, 0.05, -3.0);
  const StrikingBody bat{p_i, Eigen::Vector3d(0, 0, 1.0)};
  BallisticFilterOptions o;
  o.restitution = 0.7;
  if (new_observer) {
    o.accel_sigma_m_s2 = 0.05;
  } else {
    o.accel_sigma_m_s2 = 0.5;
    o.restitution_sigma = 0.0;
    o.impact_velocity_sigma_m_s = 0.6;
  }
  const Eigen::Vector3d g = o.gravity_m_s2;
  // The truth: ballistic into the bat, the restitution law out of it.
  const Eigen::Vector3d v_rel = v1 - bat.velocity_m_s;
  const Eigen::Vector3d v2 = bat.velocity_m_s + v_rel - (1.0 + o.restitution) * v_rel.z() * Eigen::Vector3d::UnitZ();
  auto truth = [&](double t) -> Eigen::Vector3d {
    const double d = t - t_i;
    return p_i + (d < 0 ? v1 : v2) * d + 0.5 * d * d * g;
  };
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.15);
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.15 * 0.15;
  double sq = 0.0, raw_sq = 0.0;
  int n = 0;
  for (int run = 0; run < 40; ++run) {
    BallisticFilter f(o);
    f.init(field, truth(field) + Eigen::Vector3d(0.002, -0.002, 0.001), Eigen::Matrix3d::Identity() * 4e-6,
           v1 + g * (field - t_i), 0.3);
    bool hit = false;
    for (int k = 2; k <= 60; ++k) {
      const double t = k * field;
      if (!hit && t_i <= t) {
        f.predict(t_i);
        f.apply_impact(bat);
        hit = true;
      }
      f.predict(t);
      // The image: the exposure average of the path.
      Eigen::Vector3d avg = Eigen::Vector3d::Zero();
      for (int j = 0; j < 64; ++j) avg += truth(t - 0.5 * e + (j + 0.5) * e / 64) / 64.0;
      ExposureModel m;
      if (new_observer && std::abs(t_i - t) < 0.5 * e) {
        m = exposure_model_for_impact(t, e, t_i, v1, v2);
      }
      std::vector<PixelObservation> obs;
      for (const PinholeCamera* cam : {&left, &right}) {
        const Eigen::Vector2d z = *cam->project(avg) + Eigen::Vector2d(noise(rng), noise(rng));
        const auto in = f.pixel_innovation(*cam, z, R, m);
        f.apply_pixel_update(*cam, z, R, *in, m);
        obs.push_back({cam == &left ? 0 : 1, z, 0.15});
      }
      if (t < t_i) continue;  // from the impact on, where the earlier observer forgot the flight
      sq += (f.state().position() - truth(t)).squaredNorm();
      // The raw reference: the least-squares point of the two rays.
      const CameraRig rig({left, right});
      if (const auto tri = rig.triangulate(obs)) raw_sq += (tri->position_m - truth(t)).squaredNorm();
      ++n;
    }
  }
  if (raw_rmse_m) *raw_rmse_m = std::sqrt(raw_sq / n);
  return std::sqrt(sq / n);
}

TEST(BallisticFilter, BattedFlightIsAveragedDownThroughTheImpact) {
  double raw = 0.0;
  const double now = batted_flight_rmse_m(true, &raw);
  const double before = batted_flight_rmse_m(false, nullptr);
  std::printf("batted flight: raw %.3f mm, before %.3f mm, now %.3f mm\n", raw * 1e3, before * 1e3, now * 1e3);
  // Measured: raw 0.82, before 0.72, now 0.53 mm (the residual impact
  // uncertainty, 0.15 m/s and 3 % of the restitution, is nearly a velocity
  // reset, so the 40 fields after the impact average like a fresh track).
  EXPECT_LT(now, 0.7 * raw);
  EXPECT_GT(before, 0.85 * raw);
  EXPECT_LT(now, 0.8 * before);
}

}  // namespace
}  // namespace vigil
