// A chip in the simulator must fly, bounce and settle the way the chip
// model the geometry publishes describes, or chip detection cannot be
// tested on it.
#include "vigil/ssl/sim/ball_flight.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vigil::sim {
namespace {

const BallModelChipFixedLoss kModel{0.75, 0.90, 0.56};

FlyingBall chip(double vx, double vz) {
  FlyingBall b;
  b.p_m << 0.0, 0.0, 0.0215;
  b.v_m_s << vx, 0.0, vz;
  b.airborne = true;
  return b;
}

TEST(BallFlight, FliesTheParabolaOfGravityUntilItLands) {
  const FlightOptions o;
  FlyingBall b = chip(2.0, 3.0);
  const double landing = 2.0 * 3.0 / o.gravity_m_s2;
  const double dt = 1.0 / 600.0;
  double t = 0.0;
  while (t + dt < landing) {
    EXPECT_EQ(fly(b, dt, kModel, o), 0.0);
    t += dt;
    EXPECT_NEAR(b.p_m.z(), 0.0215 + 3.0 * t - 0.5 * o.gravity_m_s2 * t * t, 1e-12);
    EXPECT_NEAR(b.v_m_s.z(), 3.0 - o.gravity_m_s2 * t, 1e-12);
    EXPECT_NEAR(b.p_m.x(), 2.0 * t, 1e-12);
    ASSERT_TRUE(b.airborne);
  }
  EXPECT_NEAR(time_to_floor(b.p_m.z(), b.v_m_s.z(), o), landing - t, 1e-12);
}

TEST(BallFlight, BouncesKeepTheRestitutionAndTheDampingOfEachHop) {
  const FlightOptions o;
  const double g = o.gravity_m_s2;
  FlyingBall b = chip(2.0, 3.0);
  const double t1 = 2.0 * 3.0 / g;
  // Just after the first contact: up at damping_z of the landing speed,
  // forward at damping_xy_first_hop.
  const double eps = 1e-3;
  fly(b, t1 + eps, kModel, o);
  EXPECT_EQ(b.hops, 1);
  EXPECT_NEAR(b.v_m_s.z(), 0.56 * 3.0 - g * eps, 1e-12);
  EXPECT_NEAR(b.v_m_s.x(), 0.75 * 2.0, 1e-12);
  EXPECT_NEAR(b.p_m.x(), 2.0 * t1 + 0.75 * 2.0 * eps, 1e-12);
  // The second hop, damping_xy_other_hops from then on.
  const double t2 = 2.0 * 0.56 * 3.0 / g;
  fly(b, t2, kModel, o);
  EXPECT_EQ(b.hops, 2);
  EXPECT_NEAR(b.v_m_s.x(), 0.90 * 0.75 * 2.0, 1e-12);
  EXPECT_NEAR(b.v_m_s.z(), 0.56 * 0.56 * 3.0 - g * eps, 1e-12);
}

TEST(BallFlight, HopsGetLowerUntilTheBallRolls) {
  const FlightOptions o;
  FlyingBall b = chip(3.0, 4.0);
  double t = 0.0, left = 0.0;
  double apex = 0.0, last_apex = 1e9;
  int hops = 0;
  while (b.airborne && t < 10.0) {
    left = fly(b, 1e-3, kModel, o);
    t += 1e-3;
    apex = std::max(apex, b.p_m.z());
    if (b.hops != hops) {  // a new hop: each is lower by damping_z^2
      if (hops > 0) {
        EXPECT_LT(apex, last_apex);
      }
      last_apex = apex;
      apex = 0.0;
      hops = b.hops;
    }
  }
  ASSERT_FALSE(b.airborne);
  EXPECT_GT(b.hops, 3);
  EXPECT_EQ(b.p_m.z(), 0.0215);
  EXPECT_EQ(b.v_m_s.z(), 0.0);
  EXPECT_GT(b.v_m_s.x(), 0.0) << "it rolls on";
  EXPECT_GE(left, 0.0);
  EXPECT_LT(left, 1e-3);
}

TEST(BallFlight, TheStepLengthDoesNotChangeTheFlight) {
  const FlightOptions o;
  FlyingBall fine = chip(2.0, 3.5), coarse = fine;
  for (int i = 0; i < 300; ++i) fly(fine, 1.0 / 240.0, kModel, o);
  for (int i = 0; i < 5; ++i) fly(coarse, 0.25, kModel, o);
  EXPECT_EQ(fine.hops, coarse.hops);
  EXPECT_LT((fine.p_m - coarse.p_m).norm(), 1e-12);
  EXPECT_LT((fine.v_m_s - coarse.v_m_s).norm(), 1e-12);
}

}  // namespace
}  // namespace vigil::sim
