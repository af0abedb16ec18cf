#include "vigil/ssl/filters/flight_deceleration.h"

#include "vigil/ssl/filters/chip_filter.h"
#include "vigil/ssl/testing/chip_flight.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace vigil {
namespace {

// One hop's centres at 60 Hz: moving at 3 m/s along (0.6, 0.8), slowing at
// decel, with 3 mm of noise per axis.
HopFit hop(double decel_m_s2, double duration_s, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.003);
  const Eigen::Vector2d u(0.6, 0.8);
  HopFit f;
  for (double t = 0.0; t <= duration_s; t += 1.0 / 60.0) {
    const double s = 3.0 * t - 0.5 * decel_m_s2 * t * t;
    f.add(10.0 + t, Eigen::Vector2d(1.0, -2.0) + s * u + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return f;
}

TEST(FlightDeceleration, AHopFitFindsTheDecelerationWithinItsOwnSigma) {
  int within = 0;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const HopFit::Result r = hop(0.45, 0.6, seed).result();
    ASSERT_TRUE(r.ok);
    const double sigma = std::sqrt(r.variance_m2_s4);
    EXPECT_LT(sigma, 0.1);  // 36 centres over 0.6 s
    if (std::abs(r.decel_m_s2 - 0.45) <= 2.0 * sigma && std::abs(r.cross_accel_m_s2) <= 2.0 * sigma) ++within;
  }
  EXPECT_GE(within, 15);  // ~95 % of each expected
}

TEST(FlightDeceleration, AShortHopIsUncertainAndCountsForLittle) {
  const HopFit::Result long_hop = hop(0.45, 0.6, 1).result();
  const HopFit::Result short_hop = hop(0.45, 0.15, 2).result();
  ASSERT_TRUE(long_hop.ok && short_hop.ok);
  EXPECT_GT(short_hop.variance_m2_s4, 50.0 * long_hop.variance_m2_s4);  // ~ duration^-5
  FlightDecelerationEstimate e;
  e.add(long_hop);
  const double before = e.decel_m_s2();
  HopFit::Result wild = short_hop;
  wild.decel_m_s2 = 5.0;  // far off, as noise puts a short hop
  e.add(wild);
  EXPECT_NEAR(e.decel_m_s2(), before, 0.05);
}

TEST(FlightDeceleration, TooFewCentresOrNoMotionGiveNoResult) {
  EXPECT_FALSE(hop(0.45, 0.05, 1).result().ok);  // 4 centres
  HopFit still;
  for (int k = 0; k < 20; ++k) still.add(k / 60.0, Eigen::Vector2d(1.0, 1.0));
  EXPECT_FALSE(still.result().ok);  // no direction to measure along
}

TEST(FlightDeceleration, ConsistentHopsLeaveLittleUnmodelledNoiseScatteredOnesMore) {
  FlightDecelerationEstimate consistent, scattered;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    consistent.add(hop(0.45, 0.6, seed).result());
    scattered.add(hop(seed % 2 ? 0.1 : 0.8, 0.6, seed).result());  // the deceleration varies by hop
  }
  EXPECT_NEAR(consistent.decel_m_s2(), 0.45, 0.05);
  EXPECT_LT(consistent.unmodelled_accel_sigma_m_s2(), 0.05);
  EXPECT_GT(scattered.unmodelled_accel_sigma_m_s2(), 0.2);
}

TEST(FlightDeceleration, TheChipFilterSlowsTheBallInFlight) {
  ChipFilterOptions o;
  o.horizontal_decel_m_s2 = 0.45;
  BallModelChipFixedLoss model;
  ChipFilter::Vec6 x;
  x << 0.0, 0.0, 0.5, 3.0, 4.0, 2.0;
  ChipFilter f = testing::flying_chip_filter(x);
  f.predict(0.2, model, o);
  EXPECT_NEAR(f.velocity().head<2>().norm(), 5.0 - 0.45 * 0.2, 1e-3);
  EXPECT_NEAR(f.position().head<2>().norm(), 5.0 * 0.2 - 0.5 * 0.45 * 0.04, 1e-3);
  EXPECT_NEAR(f.velocity().z(), 2.0 - o.gravity_m_s2 * 0.2, 1e-9);  // the height is gravity's alone
}

}  // namespace
}  // namespace vigil
