#include "vigil/stereo/filters/impact_law_estimator.h"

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
                      s.velocity_error_m_s.allFinite() && std::isfinite(s.observer_velocity_variance) &&
                      std::isfinite(s.prior_velocity_variance);
  if (!finite || !(a > o_.min_approach_speed_m_s) || !(std::abs(s.normal.norm() - 1.0) < 1e-6) ||
      !(s.velocity_error_m_s.norm() <= o_.max_velocity_error_m_s)) {
    ++rejected_;
    return false;
  }
  const double along = s.velocity_error_m_s.dot(s.normal);
  // v_after . n = v_body . n + e a: an error along the normal of `along` is
  // a restitution off by along / a.
  const double e = s.restitution_used + along / a;
  if (!(e >= o_.min_sample_restitution && e <= o_.max_sample_restitution)) {
    ++rejected_;
    return false;
  }
  const double w = a * a;
  sum_w_ += w;
  sum_we_ += w * e;
  sum_we2_ += w * e * e;
  sum_tangential2_ += (s.velocity_error_m_s - along * s.normal).squaredNorm();
  sum_noise_variance_ += std::max(0.0, s.observer_velocity_variance) + std::max(0.0, s.prior_velocity_variance);
  ++samples_;
  return true;
}

ImpactLaw ImpactLawEstimator::law() const {
  if (!learned()) return configured_;
  const double n = samples_;
  const double noise2 = sum_noise_variance_ / n;  // per axis, per sample
  // Across the normal: the residual alone (2 components per sample).
  const double residual2 = std::max(0.0, sum_tangential2_ / (2.0 * n) - noise2);
  // Along it, around the weighted mean: sum a^2 (e - e_hat)^2, whose
  // expectation is (n - 1)(residual^2 + noise) + spread^2 (sum a^2 -
  // sum a^4 / sum a^2); the last term dropped (many samples), by moments
  // spread^2 = (that - (n - 1)(residual^2 + noise)) / sum a^2.
  const double e_hat = sum_we_ / sum_w_;
  const double normal2 = std::max(0.0, sum_we2_ - sum_w_ * e_hat * e_hat);
  const double spread2 = std::max(0.0, (normal2 - (n - 1.0) * (residual2 + noise2)) / sum_w_);
  // The mean's standard error: each sample's e is good to
  // sqrt(residual^2 + noise + spread^2 a^2) / a.
  const double se2 = (n * (residual2 + noise2) + spread2 * sum_w_) / (sum_w_ * sum_w_);
  ImpactLaw law;
  law.restitution = std::clamp(e_hat, 0.0, 1.0);
  law.restitution_sigma = std::max(o_.min_restitution_sigma, std::sqrt(spread2 + se2));
  law.residual_sigma_m_s = std::max(o_.min_residual_sigma_m_s, std::sqrt(residual2));
  if (!std::isfinite(law.restitution) || !std::isfinite(law.restitution_sigma) ||
      !std::isfinite(law.residual_sigma_m_s))
    return configured_;
  return law;
}

}  // namespace vigil
