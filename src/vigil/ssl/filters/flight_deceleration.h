// What measured flights show of the horizontal deceleration of a ball in the
// air (chip_filter.h, ChipFilterOptions::horizontal_decel_m_s2).
//
// Each hop between two floor contacts is fitted on its own: x(t) and y(t)
// as quadratics by least squares over the measured centres (a source that
// reports heights). The fitted acceleration, split along and across the
// hop's mean horizontal velocity, is one noisy measurement of the
// deceleration, its variance from the fit's own residuals. The hops are
// combined by inverse variance (a hop too short to determine the value
// counts for little), and what they scatter beyond their own noise is
// acceleration the model does not know: the chip filter's process noise.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/filters/weighted_estimate.h"

#include <Eigen/Core>

namespace vigil {

/// Least-squares quadratic fit of one hop's measured centres, kept as sums
/// (constant size: the tracker's data is copied every step).
class HopFit {
 public:
  void add(TimeS t, const Eigen::Vector2d& p_m);
  void clear() { *this = HopFit{}; }
  int size() const { return n_; }

  struct Result {
    bool ok = false;
    double decel_m_s2 = 0.0;        // along the hop's velocity, positive when slowing
    double cross_accel_m_s2 = 0.0;  // across it (the model has none)
    double variance_m2_s4 = 0.0;    // of each of the two (isotropic noise)
  };
  /// Needs min_points centres (at least 4: three coefficients per axis and
  /// a residual to measure the noise by) and a ball moving at min_speed.
  Result result(int min_points = 8, double min_speed_m_s = 0.3) const;

 private:
  TimeS t0_s_ = 0.0;                      // first centre: times are relative to it
  Eigen::Vector2d p0_m_ = Eigen::Vector2d::Zero();  // ... and positions
  int n_ = 0;
  double t_last_s_ = 0.0;                 // relative
  double st_[5] = {0, 0, 0, 0, 0};        // sum of t^k
  Eigen::Vector2d sxt_[3] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};  // sum of p t^k
  double sxx_ = 0.0;                      // sum of |p|^2
};

/// The hops of measured flights so far (chip_stage.cc).
struct FlightDecelerationEstimate {
  WeightedEstimate along;  // deceleration, m/s^2
  WeightedEstimate cross;  // acceleration across the motion, m/s^2

  /// A hop's fit. One without a cross term (a hop seen only as ground
  /// projections: chip_fit.h, fit_projected_hop) teaches the deceleration
  /// only.
  void add(const HopFit::Result& r, bool has_cross = true);
  int hops() const { return along.count(); }
  double decel_m_s2() const { return along.mean(); }
  /// 1-sigma of the horizontal acceleration the learned model leaves
  /// unexplained, per axis: the hops' scatter along and across the motion
  /// beyond their noise, plus the uncertainty of the learned mean itself.
  double unmodelled_accel_sigma_m_s2() const;
};

}  // namespace vigil
