// Summary statistics of a set of errors: what every accuracy report prints.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <vector>

namespace vigil {

struct ErrorStats {
  std::size_t n = 0;
  double rmse = 0, mean = 0, median = 0, p95 = 0, max = 0;
};

/// Sorts a copy; empty input gives n = 0 and zeros.
ErrorStats error_stats(std::vector<double> errors);

/// Mean and sample standard deviation (n - 1) of the finite values: NaN
/// when there are none, a std of 0 for one value (or equal values, up to
/// rounding). For spreads across runs or events.
struct MeanStd {
  double mean = std::numeric_limits<double>::quiet_NaN(), std = std::numeric_limits<double>::quiet_NaN();
};
MeanStd mean_std(const std::vector<double>& xs);

}  // namespace vigil
