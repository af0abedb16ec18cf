#pragma once
// The law a reported impact follows: restitution along the striking body's
// motion, with the uncertainties the observer adds on top of the mapped
// velocity covariance (BallisticFilter::apply_impact).

namespace vigil {

struct ImpactLaw {
  /// Coefficient of restitution along the body's normal (a bat moves along
  /// its face's normal).
  double restitution = 0.8;
  /// 1-sigma of the restitution, times the approach speed along the normal.
  double restitution_sigma = 0.03;
  /// Isotropic 1-sigma residual of the velocity after the impact (m/s): the
  /// body's velocity error, friction, spin.
  double residual_sigma_m_s = 0.15;
};

}  // namespace vigil
