#include "vigil/filters/impact_law_estimator.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace vigil {

bool ImpactLawEstimatorOptions::IsValid(std::string* error) const {
  if (min_impacts < 2 || !(min_restitution_sigma >= 0.0) || !(min_residual_sigma_m_s >= 0.0) ||
      !(max_velocity_error_m_s > 0.0)) {
    if (error)
      *error = "ImpactLawEstimatorOptions: min_impacts must be >= 2, the floors >= 0, max_velocity_error_m_s > 0";
    return false;
  }
  return true;
}

ImpactLawEstimator::ImpactLawEstimator(const ImpactLaw& configured, const ImpactLawEstimatorOptions& options)
    : configured_(configured), o_(options) {}

bool ImpactLawEstimator::add(const ImpactSample& s) {
  const double a = s.approach_speed_m_s;
  const bool finite = s.normal.allFinite() && std::isfinite(a) && std::isfinite(s.restitution_used) &&
                      s.velocity_error_m_s.allFinite() && std::isfinite(s.observer_velocity_variance);
  if (!finite || !(a > 0.1) || !(std::abs(s.normal.norm() - 1.0) < 1e-6) ||
      !(s.velocity_error_m_s.norm() <= o_.max_velocity_error_m_s)) {
    ++rejected_;
    return false;
  }
  const double along = s.velocity_error_m_s.dot(s.normal);
  // v_after . n = v_body . n + e a: an error along the normal of `along` is
  // a restitution off by along / a.
  const double e = s.restitution_used + along / a;
  const double w = a * a;
  sum_w_ += w;
  sum_we_ += w * e;
  sum_we2_ += w * e * e;
  sum_tangential2_ += (s.velocity_error_m_s - along * s.normal).squaredNorm();
  sum_observer_variance_ += std::max(0.0, s.observer_velocity_variance);
  ++samples_;
  return true;
}

ImpactLaw ImpactLawEstimator::law() const {
  if (!learned()) return configured_;
  const double n = samples_;
  const double e_hat = sum_we_ / sum_w_;
  // Along the normal, what the estimated restitution leaves: sum w (e - e_hat)^2,
  // the squared velocity residuals a^2 (e - e_hat)^2.
  const double normal2 = std::max(0.0, sum_we2_ - sum_w_ * e_hat * e_hat);
  // Per-axis residual variance: 3 components per sample, one parameter fitted.
  const double scatter2 = (normal2 + sum_tangential2_) / std::max(1.0, 3.0 * n - 1.0);
  // Less what the observer's own velocity uncertainty puts into each sample.
  const double residual2 = std::max(0.0, scatter2 - sum_observer_variance_ / n);
  ImpactLaw law;
  law.restitution = e_hat;
  // The standard error of the weighted mean: each sample's e is good to
  // residual / a, so var(e_hat) = residual^2 / sum a^2.
  law.restitution_sigma = std::max(o_.min_restitution_sigma, std::sqrt(scatter2 / sum_w_));
  law.residual_sigma_m_s = std::max(o_.min_residual_sigma_m_s, std::sqrt(residual2));
  if (!std::isfinite(law.restitution) || !std::isfinite(law.restitution_sigma) ||
      !std::isfinite(law.residual_sigma_m_s))
    return configured_;
  return law;
}

}  // namespace vigil
