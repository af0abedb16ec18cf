#include "vigil/stereo/eval/oracle_floor.h"
#include "vigil/core/units.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace vigil {
namespace {

constexpr double kField = 1.0 / 60.0;

// A ball whose state is propagated exactly, phase by phase, without the
// floor's own formulas: flight under gravity, a hand as one cubic from the
// catch (acceleration a_W + j_W tau), impacts as a velocity step.
struct ExactBall {
  struct Phase {
    double t_s;
    bool hand;
    Eigen::Vector3d a_W, j_W, dv_W;  // the hold's cubic; an impact's step
  };
  Eigen::Vector3d p0_W, v0_W;
  std::vector<Phase> phases;  // in time order, after t = 0 (in flight)

  Eigen::Vector3d at(double t_s) const {
    Eigen::Vector3d p = p0_W, v = v0_W;
    double t = 0.0;
    Phase cur{0.0, false, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
    auto advance = [&](double until) {
      const double tau = until - t;
      const Eigen::Vector3d a = cur.hand ? cur.a_W : Eigen::Vector3d(0, 0, -kGravity_m_s2);
      const Eigen::Vector3d j = cur.hand ? cur.j_W : Eigen::Vector3d::Zero();
      p += v * tau + a * tau * tau / 2 + j * tau * tau * tau / 6;
      v += a * tau + j * tau * tau / 2;
      t = until;
    };
    for (const Phase& ph : phases) {
      if (ph.t_s >= t_s) break;
      advance(ph.t_s);
      v += ph.dv_W;
      cur = ph;
    }
    advance(t_s);
    return p;
  }
};

std::vector<double> field_times(int n, double offset_s = 0.003) {
  std::vector<double> t;
  for (int k = 0; k < n; ++k) t.push_back(offset_s + k * kField);
  return t;
}

TEST(OracleFloor, ExactFlightHandFlightIsReproducedFromTheFirstDeterminedField) {
  ExactBall ball;
  ball.p0_W = Eigen::Vector3d(0.1, -0.02, 0.9);
  ball.v0_W = Eigen::Vector3d(-0.5, 0.06, 4.1);
  ball.phases.push_back({0.6, true, Eigen::Vector3d(2.0, -1.0, 35.0), Eigen::Vector3d(-20.0, 8.0, -90.0), {0, 0, 0}});
  ball.phases.push_back({0.86, false, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}});
  const std::vector<PhaseEvent> events = {{0.6, PhaseEventKind::kCatch}, {0.86, PhaseEventKind::kThrow}};
  const std::vector<double> t = field_times(90);
  std::vector<Eigen::Vector3d> raw;
  for (double tk : t) raw.push_back(ball.at(tk));
  // One cubic per hold, and knots every 0.1 s (the cubic is a special case).
  for (double knot_s : {0.0, 0.1}) {
    OracleFloorOptions o;
    o.hand_knot_interval_s = knot_s;
    const OracleFloorSeries s = oracle_floor(events, t, raw, o);
    ASSERT_EQ(s.points.size(), t.size());
    EXPECT_EQ(s.inconsistent_events, 0);
    EXPECT_FALSE(s.points[0].determined);  // one point, two parameters
    int determined = 0;
    for (std::size_t k = 0; k < t.size(); ++k) {
      const OracleFloorPoint& p = s.points[k];
      EXPECT_EQ(p.in_hand, t[k] > 0.6 && t[k] <= 0.86) << t[k];
      if (!p.determined) continue;
      ++determined;
      EXPECT_LT((p.p_m - raw[k]).norm(), 1e-9) << "t " << t[k] << " knots " << knot_s;
      EXPECT_GT(p.variance_factor, 0.0);
      EXPECT_LE(p.variance_factor, 1.0 + 1e-9);
    }
    // Undetermined: the first point, and the first field of each cubic
    // piece (its a and j have one row).
    EXPECT_GE(determined, static_cast<int>(t.size()) - (knot_s > 0 ? 5 : 2));
    EXPECT_EQ(s.parameters, knot_s > 0 ? 2 + 2 * 3 : 2 + 2);
  }
}

TEST(OracleFloor, AnImpactGivesTheVelocityAFreeStep) {
  ExactBall ball;
  ball.p0_W = Eigen::Vector3d(0.0, 0.0, 1.2);
  ball.v0_W = Eigen::Vector3d(0.1, 0.0, 0.5);
  ball.phases.push_back({0.5, false, {0, 0, 0}, {0, 0, 0}, Eigen::Vector3d(0.02, -0.03, 7.0)});
  const std::vector<double> t = field_times(70);
  std::vector<Eigen::Vector3d> raw;
  for (double tk : t) raw.push_back(ball.at(tk));
  const OracleFloorSeries s = oracle_floor({{0.5, PhaseEventKind::kImpact}}, t, raw);
  EXPECT_EQ(s.parameters, 3);
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!s.points[k].determined) continue;
    EXPECT_LT((s.points[k].p_m - raw[k]).norm(), 1e-9) << t[k];
  }
}

// A ball thrown between its first and second field: the hold ongoing at the
// first point has no field inside it, so its acceleration and jerk are
// never told apart from the flight's p0 and v0 (the fit stays rank
// deficient). The positions are still fitted exactly: the estimate is the
// data's projection on the model, not the raw point.
TEST(OracleFloor, AHoldNoFieldSawStillLeavesTheFlightEstimated) {
  ExactBall ball;
  ball.p0_W = Eigen::Vector3d(0.0, 0.1, 0.8);
  ball.v0_W = Eigen::Vector3d(0.4, 0.0, 4.0);
  const std::vector<double> t = field_times(40);
  std::vector<Eigen::Vector3d> raw;
  for (double tk : t) raw.push_back(ball.at(tk));
  const OracleFloorSeries s = oracle_floor({{t[0] + 0.005, PhaseEventKind::kThrow}}, t, raw);
  EXPECT_TRUE(s.points[0].in_hand);
  EXPECT_EQ(s.parameters, 4);
  for (std::size_t k = 3; k < t.size(); ++k) {
    EXPECT_FALSE(s.points[k].determined) << t[k];
    EXPECT_LT((s.points[k].p_m - raw[k]).norm(), 1e-9) << t[k];
    EXPECT_LT(s.points[k].variance_factor, 0.9) << t[k];  // an average, not the raw point
  }
}

// Flight only, white noise: the floor at the last of n equally spaced
// points is a straight-line (p, v) fit's endpoint (gravity is known), whose
// variance is sigma^2 (1/n + (t_n - mean t)^2 / sum (t_i - mean t)^2)
// = sigma^2 2 (2n - 1) / (n (n + 1)).
TEST(OracleFloor, NoisyFlightMatchesTheLeastSquaresEndpointVariance) {
  constexpr int kPoints = 30, kSeeds = 2000;
  constexpr double kSigma = 1e-3;
  const double expected = kSigma * kSigma * 2.0 * (2 * kPoints - 1) / (kPoints * (kPoints + 1.0));
  ExactBall ball;
  ball.p0_W = Eigen::Vector3d(0.2, 0.1, 0.8);
  ball.v0_W = Eigen::Vector3d(-0.4, 0.05, 4.0);
  const std::vector<double> t = field_times(kPoints);
  double sum_sq = 0.0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::normal_distribution<double> noise(0.0, kSigma);
    std::vector<Eigen::Vector3d> raw;
    for (double tk : t) raw.push_back(ball.at(tk) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    const OracleFloorSeries s = oracle_floor({}, t, raw);
    ASSERT_TRUE(s.points.back().determined);
    EXPECT_NEAR(s.points.back().variance_factor, expected / (kSigma * kSigma), 1e-9);
    sum_sq += (s.points.back().p_m - ball.at(t.back())).squaredNorm();
  }
  // Three axes a seed: the mean of 3 kSeeds squared normal errors has a
  // relative standard deviation of sqrt(2 / (3 kSeeds)) = 1.8 %; 4 of them.
  const double mse = sum_sq / (3.0 * kSeeds);
  EXPECT_NEAR(mse / expected, 1.0, 4.0 * std::sqrt(2.0 / (3.0 * kSeeds))) << mse << " vs " << expected;
}

// The same fields with a hold in place of the second half of the flight: the
// hold's acceleration and jerk are two more unknowns per axis, which the
// data must pay for, so the floor is higher than a flight's.
TEST(OracleFloor, AHoldCostsMoreThanAFlightOfTheSameLength) {
  constexpr int kPoints = 45, kSeeds = 400;
  constexpr double kSigma = 1e-3;
  const std::vector<double> t = field_times(kPoints);
  const double catch_s = t[15] + 0.005;
  ExactBall flight;
  flight.p0_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  flight.v0_W = Eigen::Vector3d(0.3, 0.0, 2.0);
  ExactBall held = flight;
  held.phases.push_back({catch_s, true, Eigen::Vector3d(0, 0, 5.0), Eigen::Vector3d(0, 0, -20.0), {0, 0, 0}});
  double sq_flight = 0.0, sq_held = 0.0, factor_flight = 0.0, factor_held = 0.0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::normal_distribution<double> noise(0.0, kSigma);
    std::vector<Eigen::Vector3d> raw_flight, raw_held;
    for (double tk : t) {
      const Eigen::Vector3d n(noise(rng), noise(rng), noise(rng));
      raw_flight.push_back(flight.at(tk) + n);
      raw_held.push_back(held.at(tk) + n);
    }
    const OracleFloorSeries f = oracle_floor({}, t, raw_flight);
    const OracleFloorSeries h = oracle_floor({{catch_s, PhaseEventKind::kCatch}}, t, raw_held);
    for (int k = 16; k < kPoints; ++k) {
      sq_flight += (f.points[k].p_m - flight.at(t[k])).squaredNorm();
      sq_held += (h.points[k].p_m - held.at(t[k])).squaredNorm();
      if (seed == 0) factor_flight += f.points[k].variance_factor, factor_held += h.points[k].variance_factor;
    }
  }
  EXPECT_GT(factor_held, 2.0 * factor_flight);
  EXPECT_GT(sq_held, 2.0 * sq_flight);
  // Neither is worse than the raw points themselves.
  EXPECT_LT(sq_held, (kPoints - 16) * kSeeds * 3 * kSigma * kSigma);
}

TEST(OracleFloor, ThePhaseAtTheFirstPointComesFromTheEvents) {
  const std::vector<double> t = field_times(10, 0.5);
  const std::vector<Eigen::Vector3d> raw(t.size(), Eigen::Vector3d(0, 0, 1));
  // The next event is a throw: the ball is in a hand until then.
  EXPECT_TRUE(oracle_floor({{0.6, PhaseEventKind::kThrow}}, t, raw).points[0].in_hand);
  // The last event before was a catch, whatever comes next.
  EXPECT_TRUE(oracle_floor({{0.1, PhaseEventKind::kCatch}, {0.7, PhaseEventKind::kCatch}}, t, raw).points[0].in_hand);
  EXPECT_FALSE(oracle_floor({{0.6, PhaseEventKind::kCatch}}, t, raw).points[0].in_hand);
  EXPECT_FALSE(oracle_floor({}, t, raw).points[0].in_hand);
  // Two throws in a row: the catch between them is missing.
  EXPECT_EQ(oracle_floor({{0.52, PhaseEventKind::kThrow}, {0.55, PhaseEventKind::kThrow}}, t, raw).inconsistent_events,
            1);
}

TEST(OracleFloor, RejectsTimesOutOfOrder) {
  EXPECT_THROW(oracle_floor({}, {0.1, 0.0}, {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}), std::invalid_argument);
  EXPECT_THROW(oracle_floor({}, {0.1}, {}), std::invalid_argument);
  EXPECT_TRUE(oracle_floor({}, {}, {}).points.empty());
}

}  // namespace
}  // namespace vigil
