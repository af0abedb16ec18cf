// Combining noisy measurements of one quantity, each with its own variance:
// by inverse variance, so that a measurement that hardly determines the
// value hardly moves the estimate.
#pragma once

namespace vigil {

/// Inverse-variance combination of measurements of one quantity, with the
/// spread between them beyond their own noise (DerSimonian-Laird).
class WeightedEstimate {
 public:
  void add(double value, double variance);
  int count() const { return n_; }
  double weight_sum() const { return sw_; }
  double mean() const { return sw_ > 0.0 ? swx_ / sw_ : 0.0; }
  double standard_error() const;
  /// Variance of the true value between measurements (0 when they agree
  /// within their noise).
  double spread_variance() const;
  /// The same for a quantity whose true mean is known to be zero.
  double spread_variance_about_zero() const;

 private:
  double sw_ = 0.0, sww_ = 0.0, swx_ = 0.0, swxx_ = 0.0;
  int n_ = 0;
};

}  // namespace vigil
