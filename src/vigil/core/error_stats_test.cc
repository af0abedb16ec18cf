#include "vigil/core/error_stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <random>
#include <vector>

namespace vigil {
namespace {

// Expected values worked out by hand in each test's comment.
void expect_stats(const ErrorStats& s, std::size_t n, double rmse, double mean, double median, double p95,
                  double max) {
  EXPECT_EQ(s.n, n);
  EXPECT_NEAR(s.rmse, rmse, 1e-12);
  EXPECT_NEAR(s.mean, mean, 1e-12);
  EXPECT_NEAR(s.median, median, 1e-12);
  EXPECT_NEAR(s.p95, p95, 1e-12);
  EXPECT_EQ(s.max, max);
}

TEST(ErrorStats, EmptyInputGivesZeros) { expect_stats(error_stats({}), 0, 0.0, 0.0, 0.0, 0.0, 0.0); }

TEST(ErrorStats, SingleValue) { expect_stats(error_stats({0.25}), 1, 0.25, 0.25, 0.25, 0.25, 0.25); }

TEST(ErrorStats, OddCountUnsorted) {
  // {3, 1, 2}: sorted 1 2 3. rmse sqrt(14 / 3); median the middle one;
  // p95 at position 0.95 * 2 = 1.9: 2 + 0.9 (3 - 2) = 2.9.
  expect_stats(error_stats({3.0, 1.0, 2.0}), 3, std::sqrt(14.0 / 3.0), 2.0, 2.0, 2.9, 3.0);
}

TEST(ErrorStats, EvenCountInterpolatesMedian) {
  // {4, 1, 3, 2}: median half way between 2 and 3; p95 at position
  // 0.95 * 3 = 2.85: 3 + 0.85 = 3.85. rmse sqrt(30 / 4).
  expect_stats(error_stats({4.0, 1.0, 3.0, 2.0}), 4, std::sqrt(7.5), 2.5, 2.5, 3.85, 4.0);
}

TEST(ErrorStats, OneToTwenty) {
  // 1..20 shuffled: mean 10.5, sum of squares 20 * 21 * 41 / 6 = 2870,
  // median between 10 and 11, p95 at position 0.95 * 19 = 18.05:
  // 19 + 0.05 = 19.05.
  std::vector<double> e;
  for (int k = 1; k <= 20; ++k) e.push_back(k);
  std::mt19937_64 rng(5);
  std::shuffle(e.begin(), e.end(), rng);
  const std::vector<double> before = e;
  const ErrorStats s = error_stats(e);
  EXPECT_EQ(e, before) << "the input is not sorted in place";
  expect_stats(s, 20, std::sqrt(2870.0 / 20.0), 10.5, 10.5, 19.05, 20.0);
}

TEST(ErrorStats, IdenticalValuesAndZeros) {
  expect_stats(error_stats(std::vector<double>(7, 0.003)), 7, 0.003, 0.003, 0.003, 0.003, 0.003);
  expect_stats(error_stats(std::vector<double>(5, 0.0)), 5, 0.0, 0.0, 0.0, 0.0, 0.0);
}

TEST(ErrorStats, OneOutlierMovesRmseAndMaxNotMedian) {
  // Nine errors of 1 mm and one of 100 mm: rmse sqrt((9 + 10000) / 10) mm.
  std::vector<double> e(9, 0.001);
  e.push_back(0.1);
  // p95 at position 0.95 * 9 = 8.55, between the largest 1 mm and the outlier.
  expect_stats(error_stats(e), 10, 0.001 * std::sqrt(10009.0 / 10.0), (0.009 + 0.1) / 10.0, 0.001,
               0.001 + 0.55 * (0.1 - 0.001), 0.1);
}

TEST(ErrorStatsProperty, OrderedAndBounded) {
  std::mt19937_64 rng(8);
  std::exponential_distribution<double> err(200.0);
  std::uniform_int_distribution<int> len(1, 300);
  for (int i = 0; i < 200; ++i) {
    std::vector<double> e(len(rng));
    for (double& x : e) x = err(rng);
    const ErrorStats s = error_stats(e);
    EXPECT_EQ(s.n, e.size());
    EXPECT_LE(s.median, s.p95);
    EXPECT_LE(s.p95, s.max);
    EXPECT_LE(s.mean, s.rmse * (1 + 1e-12));  // mean <= rms for non-negative errors
    EXPECT_LE(s.rmse, s.max * (1 + 1e-12));
    EXPECT_EQ(s.max, *std::max_element(e.begin(), e.end()));
  }
}

TEST(MeanStd, SampleSpreadOfTheFiniteValues) {
  const MeanStd a = mean_std({1.0, 2.0, 3.0, std::numeric_limits<double>::quiet_NaN(), 6.0});
  EXPECT_DOUBLE_EQ(a.mean, 3.0);
  EXPECT_DOUBLE_EQ(a.std, std::sqrt(14.0 / 3.0));  // (4 + 1 + 0 + 9) / (4 - 1)
  const MeanStd one = mean_std({2.5});
  EXPECT_DOUBLE_EQ(one.mean, 2.5);
  EXPECT_EQ(one.std, 0.0);
  EXPECT_EQ(mean_std({0.1, 0.1, 0.1}).std, 0.0);  // equal values, up to rounding
  EXPECT_TRUE(std::isnan(mean_std({}).mean));
  EXPECT_TRUE(std::isnan(mean_std({std::numeric_limits<double>::infinity()}).std));
}

}  // namespace
}  // namespace vigil