#pragma once
// Learns the impact law of a paddle from the impacts it is seen to make.
//
// The configured restitution and residual are guesses: a real paddle's
// restitution depends on its rubber and the contact point, its velocity
// from the encoders is good to some unknown amount. The flight after an
// impact shows what the impact really did: the observer's velocity a
// while after it, against the same flight predicted from the law's
// velocity with no measurement, is the law's error at the impact (free
// flight is linear in the velocity; with drag nearly so). Along the normal
// that error is the restitution's error times the approach speed; across
// it, and what the restitution does not explain along it, is the residual.
//
// Every impact adds a sample; once there are enough, law() returns
//   - the restitution, the samples' mean weighted by the approach speed
//     squared (each measures e to within residual / speed), kept in [0, 1];
//   - the residual, from the error across the normal (2 components per
//     sample, which the restitution does not touch), less what the
//     observer's velocity uncertainty puts into each sample: after the
//     flight, and from before the impact as the impact mapped it;
//   - the restitution's spread from impact to impact, by moments: along
//     the normal the squared residuals are residual^2 + those
//     uncertainties + spread^2 a^2; its uncertainty is that spread and the
//     mean's standard error together (ImpactLaw::restitution_sigma is per
//     impact).
// Before that, and for anything not finite, the configured law. Pure
// maths, no I/O: the tracker feeds it.

#include "vigil/stereo/filters/impact_law.h"

#include <Eigen/Core>
#include <string>

namespace vigil {

struct ImpactLawEstimatorOptions {
  /// Samples before the learned law replaces the configured one.
  int min_impacts = 4;
  /// Floors: the learned uncertainties never fall below these, so that a
  /// run of lucky impacts does not make the observer trust the law blindly.
  double min_restitution_sigma = 0.003;
  double min_residual_sigma_m_s = 0.01;
  /// Samples whose velocity error is beyond this are not impacts the law
  /// describes (a glancing hit): left out.
  double max_velocity_error_m_s = 1.0;
  /// A sample's own restitution must lie in this range: an impact given to
  /// the wrong ball (one the paddle never touched, which flew on) shows as
  /// e = -1, whatever its speed.
  double min_sample_restitution = -0.2, max_sample_restitution = 1.2;
  /// Slower approaches along the normal do not measure e (the tracker does
  /// not open a sample for them either).
  double min_approach_speed_m_s = 0.1;
  bool IsValid(std::string* error) const;
};

/// What one impact showed.
struct ImpactSample {
  /// Unit normal of the impact (the body's direction of motion).
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  /// Speed of approach along the normal, > 0 (m/s).
  double approach_speed_m_s = 0.0;
  /// The restitution the observer applied.
  double restitution_used = 0.0;
  /// The observer's velocity later, minus the law's prediction of it (m/s).
  Eigen::Vector3d velocity_error_m_s = Eigen::Vector3d::Zero();
  /// The observer's own velocity variance at that time, trace / 3 (m^2/s^2).
  double observer_velocity_variance = 0.0;
  /// The velocity variance from before the impact, as the impact mapped it
  /// (A P_v A^T), trace / 3: the law's prediction carries it.
  double prior_velocity_variance = 0.0;
};

class ImpactLawEstimator {
 public:
  explicit ImpactLawEstimator(const ImpactLaw& configured = {}, const ImpactLawEstimatorOptions& options = {});

  /// Adds one impact's sample; returns false (and ignores it) when it is
  /// unusable: not finite, no approach, or a velocity error beyond the limit.
  bool add(const ImpactSample& sample);
  /// The law to apply to the next impact.
  ImpactLaw law() const;
  /// Whether law() is learned (enough samples) or the configured one.
  bool learned() const { return samples_ >= o_.min_impacts; }
  int samples() const { return samples_; }
  int rejected() const { return rejected_; }

 private:
  ImpactLaw configured_;
  ImpactLawEstimatorOptions o_;
  int samples_ = 0, rejected_ = 0;
  // Sums for the weighted restitution (weights a^2) and the residuals.
  double sum_w_ = 0.0, sum_we_ = 0.0, sum_we2_ = 0.0;
  double sum_tangential2_ = 0.0;  // |velocity error across the normal|^2
  double sum_noise_variance_ = 0.0;  // observer + prior, per axis
};

}  // namespace vigil
