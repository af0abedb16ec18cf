#include "vigil/ssl/filters/weighted_estimate.h"

#include <algorithm>
#include <cmath>

namespace vigil {

void WeightedEstimate::add(double value, double variance) {
  if (!(variance > 0.0) || !std::isfinite(value)) return;
  const double w = 1.0 / variance;
  sw_ += w;
  sww_ += w * w;
  swx_ += w * value;
  swxx_ += w * value * value;
  ++n_;
}

double WeightedEstimate::standard_error() const {
  // The mean weighs each value by w_i / sum w: with a spread tau^2 between
  // true values its variance is 1 / sum w + tau^2 sum w^2 / (sum w)^2.
  return sw_ > 0.0 ? std::sqrt(1.0 / sw_ + spread_variance() * sww_ / (sw_ * sw_)) : 0.0;
}

double WeightedEstimate::spread_variance() const {
  if (n_ < 2) return 0.0;
  const double q = swxx_ - swx_ * swx_ / sw_;  // Cochran's Q: n - 1 expected without spread
  return std::max(0.0, (q - (n_ - 1)) / (sw_ - sww_ / sw_));
}

double WeightedEstimate::spread_variance_about_zero() const {
  if (n_ < 1) return 0.0;
  return std::max(0.0, (swxx_ - n_) / sw_);  // Q about 0: n expected without spread
}

}  // namespace vigil
