#include "vigil/ssl/filters/weighted_estimate.h"

#include <gtest/gtest.h>

namespace vigil {
namespace {

TEST(WeightedEstimate, AnUncertainMeasurementHardlyMovesTheMean) {
  WeightedEstimate e;
  e.add(-10.0, 0.25);
  e.add(-10.2, 0.25);
  e.add(-25.0, 100.0);  // sigma 10: as good as no measurement
  EXPECT_NEAR(e.mean(), -10.1, 0.1);
  EXPECT_EQ(e.count(), 3);
}

TEST(WeightedEstimate, SpreadIsZeroWithinTheNoiseAndSeenBeyondIt) {
  WeightedEstimate agree, disagree;
  for (double v : {1.0, 1.1, 0.9, 1.05}) agree.add(v, 0.01);
  for (double v : {0.0, 2.0, 0.0, 2.0}) disagree.add(v, 0.01);
  EXPECT_DOUBLE_EQ(agree.spread_variance(), 0.0);
  EXPECT_NEAR(disagree.spread_variance(), 4.0 / 3.0, 0.05);  // sample variance, less the noise
  EXPECT_GT(disagree.standard_error(), agree.standard_error());
}

TEST(WeightedEstimate, IgnoresMeasurementsWithoutAVariance) {
  WeightedEstimate e;
  e.add(3.0, 0.0);
  e.add(3.0, -1.0);
  EXPECT_EQ(e.count(), 0);
  EXPECT_DOUBLE_EQ(e.mean(), 0.0);
}

}  // namespace
}  // namespace vigil
