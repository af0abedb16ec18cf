// Summary statistics of a set of errors: what every accuracy report prints.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace vigil {

struct ErrorStats {
  std::size_t n = 0;
  double rmse = 0, mean = 0, median = 0, p95 = 0, max = 0;
};

/// Sorts a copy; empty input gives n = 0 and zeros.
ErrorStats error_stats(std::vector<double> errors);

}  // namespace vigil
