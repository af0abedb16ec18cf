#include "vigil/core/error_stats.h"

#include <algorithm>
#include <cmath>

namespace vigil {

namespace {
// Linear interpolation between order statistics.
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const std::size_t i = static_cast<std::size_t>(pos);
  const double frac = pos - static_cast<double>(i);
  return i + 1 < sorted.size() ? sorted[i] * (1 - frac) + sorted[i + 1] * frac : sorted[i];
}
}  // namespace

ErrorStats error_stats(std::vector<double> e) {
  ErrorStats s;
  s.n = e.size();
  if (e.empty()) return s;
  std::sort(e.begin(), e.end());
  double sum = 0, sum2 = 0;
  for (double x : e) {
    sum += x;
    sum2 += x * x;
  }
  s.mean = sum / static_cast<double>(e.size());
  s.rmse = std::sqrt(sum2 / static_cast<double>(e.size()));
  s.median = quantile(e, 0.5);
  s.p95 = quantile(e, 0.95);
  s.max = e.back();
  return s;
}

MeanStd mean_std(const std::vector<double>& xs) {
  double sum = 0;
  std::size_t n = 0;
  for (double x : xs)
    if (std::isfinite(x)) {
      sum += x;
      ++n;
    }
  MeanStd r;
  if (n == 0) return r;
  r.mean = sum / static_cast<double>(n);
  double ss = 0;
  for (double x : xs)
    if (std::isfinite(x)) ss += (x - r.mean) * (x - r.mean);
  r.std = n > 1 ? std::sqrt(ss / static_cast<double>(n - 1)) : 0.0;
  if (r.std <= 1e-12 * std::abs(r.mean)) r.std = 0.0;  // equal values, up to rounding
  return r;
}

}  // namespace vigil
