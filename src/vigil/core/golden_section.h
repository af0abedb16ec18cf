#pragma once
// One-dimensional minimisation without derivatives, for the fits whose
// cost is smooth and unimodal on a bracket (a chip's deceleration, a
// marker's spin rate around its best grid point).

#include <cmath>

namespace vigil {

/// The minimum of a unimodal f on [lo, hi] by golden-section search: the
/// bracket shrinks by 0.618 each iteration. Returns the better of the last
/// two probes.
template <typename F>
double golden_section_minimum(F&& f, double lo, double hi, int iterations) {
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < iterations; ++it) {
    if (f1 < f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - r * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + r * (hi - lo);
      f2 = f(x2);
    }
  }
  return f1 < f2 ? x1 : x2;
}

}  // namespace vigil
