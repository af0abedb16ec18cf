#include "vigil/stereo/filters/impact_law_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace vigil {
namespace {

// Samples of a paddle whose true restitution is e_true, seen by an observer
// that applied e_used: the error along the normal is (e_true - e_used) a,
// plus an isotropic residual and the observer's own velocity noise.
ImpactSample sample(std::mt19937_64& rng, double e_true, double e_used, double residual, double observer_sigma,
                    double e_spread = 0.0) {
  std::normal_distribution<double> unit(0.0, 1.0);
  e_true += e_spread * unit(rng);
  std::uniform_real_distribution<double> speed(2.0, 6.0), tilt(-0.2, 0.2);
  ImpactSample s;
  s.normal = Eigen::Vector3d(tilt(rng), tilt(rng), 1.0).normalized();
  s.approach_speed_m_s = speed(rng);
  s.restitution_used = e_used;
  const double noise = std::hypot(residual, observer_sigma);
  s.velocity_error_m_s = (e_true - e_used) * s.approach_speed_m_s * s.normal +
                         noise * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  s.observer_velocity_variance = observer_sigma * observer_sigma;
  return s;
}

TEST(ImpactLawEstimator, TheConfiguredLawHoldsUntilEnoughImpactsAreSeen) {
  const ImpactLaw configured{0.85, 0.03, 0.15};
  ImpactLawEstimator est(configured);
  std::mt19937_64 rng(1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_TRUE(est.add(sample(rng, 0.7, 0.85, 0.02, 0.01)));
    EXPECT_FALSE(est.learned());
    EXPECT_EQ(est.law().restitution, 0.85);
    EXPECT_EQ(est.law().residual_sigma_m_s, 0.15);
  }
  EXPECT_TRUE(est.add(sample(rng, 0.7, 0.85, 0.02, 0.01)));
  EXPECT_TRUE(est.learned());
  EXPECT_NEAR(est.law().restitution, 0.7, 0.02);
}

TEST(ImpactLawEstimator, RecoversRestitutionAndResidualFromManyImpacts) {
  // Property over seeds: the estimate is within 3 standard errors of the
  // truth, and the residual within 30 % of it (60 impacts, 177 degrees of
  // freedom: its relative standard error is about 5 %).
  for (int seed = 0; seed < 20; ++seed) {
    std::mt19937_64 rng(static_cast<unsigned>(seed));
    ImpactLawEstimator est(ImpactLaw{0.6, 0.03, 0.15});
    for (int i = 0; i < 60; ++i) est.add(sample(rng, 0.72, i < 30 ? 0.6 : 0.7, 0.05, 0.02));
    const ImpactLaw law = est.law();
    EXPECT_NEAR(law.restitution, 0.72, 3.0 * law.restitution_sigma) << "seed " << seed;
    EXPECT_LT(law.restitution_sigma, 0.02) << "seed " << seed;  // no spread: little is found
    EXPECT_NEAR(law.residual_sigma_m_s, 0.05, 0.015) << "seed " << seed;
  }
}

TEST(ImpactLawEstimator, ARestitutionThatVariesFromImpactToImpactIsItsSigmaNotTheResidual) {
  // e = 0.7 +- 0.05 per impact (contact point, rubber), a residual of
  // 0.03 m/s: the spread belongs to the restitution, along the normal and
  // growing with the speed; the residual stays what it is.
  for (int seed = 0; seed < 10; ++seed) {
    std::mt19937_64 rng(static_cast<unsigned>(100 + seed));
    ImpactLawEstimator est(ImpactLaw{0.7, 0.03, 0.15});
    for (int i = 0; i < 200; ++i) est.add(sample(rng, 0.7, 0.7, 0.03, 0.01, 0.05));
    const ImpactLaw law = est.law();
    EXPECT_NEAR(law.restitution_sigma, 0.05, 0.012) << "seed " << seed;
    EXPECT_NEAR(law.residual_sigma_m_s, 0.03, 0.01) << "seed " << seed;
    EXPECT_NEAR(law.restitution, 0.7, 0.015) << "seed " << seed;
  }
}

TEST(ImpactLawEstimator, AnImpactGivenToTheWrongBallIsLeftOut) {
  // The paddle hit another ball; this one flew on: its error along the
  // normal is -(1 + e) a, a sample restitution of -1 at any speed.
  ImpactLawEstimator est(ImpactLaw{0.7, 0.03, 0.15});
  ImpactSample s;
  s.normal = Eigen::Vector3d::UnitZ();
  s.restitution_used = 0.7;
  s.approach_speed_m_s = 0.5;
  s.velocity_error_m_s = -(1.0 + 0.7) * 0.5 * s.normal;  // 0.85 m/s: inside max_velocity_error_m_s
  EXPECT_FALSE(est.add(s));
  EXPECT_EQ(est.rejected(), 1);
}

TEST(ImpactLawEstimator, AnExactLawIsTrustedOnlyDownToTheFloors) {
  ImpactLawEstimatorOptions o;
  ImpactLawEstimator est(ImpactLaw{0.7, 0.03, 0.15}, o);
  std::mt19937_64 rng(5);
  // The observer's own noise explains all the scatter: no residual is left.
  for (int i = 0; i < 30; ++i) est.add(sample(rng, 0.7, 0.7, 0.0, 0.02));
  EXPECT_NEAR(est.law().restitution, 0.7, 0.005);
  EXPECT_EQ(est.law().residual_sigma_m_s, o.min_residual_sigma_m_s);
  EXPECT_GE(est.law().restitution_sigma, o.min_restitution_sigma);
}

TEST(ImpactLawEstimator, UnusableSamplesAreCountedAndIgnored) {
  ImpactLawEstimator est(ImpactLaw{0.7, 0.03, 0.15});
  std::mt19937_64 rng(2);
  ImpactSample nan = sample(rng, 0.7, 0.7, 0.02, 0.01);
  nan.velocity_error_m_s.x() = std::numeric_limits<double>::quiet_NaN();
  ImpactSample receding = sample(rng, 0.7, 0.7, 0.02, 0.01);
  receding.approach_speed_m_s = -1.0;
  ImpactSample wild = sample(rng, 0.7, 0.7, 0.02, 0.01);
  wild.velocity_error_m_s = Eigen::Vector3d(3.0, 0.0, 0.0);  // a mis-assigned impact
  ImpactSample not_unit = sample(rng, 0.7, 0.7, 0.02, 0.01);
  not_unit.normal *= 2.0;
  for (const ImpactSample& s : {nan, receding, wild, not_unit}) EXPECT_FALSE(est.add(s));
  EXPECT_EQ(est.rejected(), 4);
  EXPECT_EQ(est.samples(), 0);
  EXPECT_EQ(est.law().restitution, 0.7);
}

TEST(ImpactLawEstimator, OptionsAreChecked) {
  ImpactLawEstimatorOptions o;
  std::string error;
  EXPECT_TRUE(o.IsValid(&error));
  o.min_impacts = 1;
  EXPECT_FALSE(o.IsValid(&error));
  EXPECT_NE(error.find("min_impacts"), std::string::npos);
}

}  // namespace
}  // namespace vigil
