#include "vigil/ssl/filters/chip_fit.h"

#include "vigil/core/golden_section.h"
#include "vigil/ssl/filters/ball_motion.h"
#include "vigil/ssl/filters/ground_projection.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace vigil {

namespace {

// The launch direction in the plane (braking acts against it); zero when
// the ball goes straight up.
Eigen::Vector2d heading_of(const Eigen::Vector3d& v0) {
  const double s = v0.head<2>().norm();
  return s > 1e-9 ? Eigen::Vector2d(v0.head<2>() / s) : Eigen::Vector2d::Zero();
}

// A point of a braked parabola (BallisticFit, fit_projected_hop) tau after
// t0, for theta = [p0, v0] and braking a along the launch direction, and
// its derivative in [p0, v0, a]. The braking turns with v0's direction:
// d(u)/d(v0_xy) = (I - u u^T) / |v0_xy|.
struct ParabolaPoint {
  Eigen::Vector3d p;
  Eigen::Matrix<double, 3, 7> dp;
};
ParabolaPoint braked_parabola(const kalman::Vec<6>& theta, double a, double tau, double gravity_m_s2) {
  const Eigen::Vector3d v0 = theta.tail<3>();
  const double speed = v0.head<2>().norm();
  const Eigen::Vector2d u = heading_of(v0);
  ParabolaPoint q;
  q.p = theta.head<3>() + v0 * tau;
  q.p.head<2>() -= 0.5 * a * tau * tau * u;
  q.p.z() -= 0.5 * gravity_m_s2 * tau * tau;
  q.dp.setZero();
  q.dp.leftCols<3>().setIdentity();
  q.dp.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity() * tau;
  if (speed > 1e-9) q.dp.block<2, 2>(0, 3) -= 0.5 * a * tau * tau * (Eigen::Matrix2d::Identity() - u * u.transpose()) / speed;
  q.dp.block<2, 1>(0, 6) = -0.5 * tau * tau * u;
  return q;
}

}  // namespace

Eigen::Vector3d BallisticFit::position_at(TimeS t, double gravity_m_s2) const {
  const double tau = t - t0_s;
  Eigen::Vector3d p = p0_m + v0_m_s * tau;
  p.head<2>() -= 0.5 * horizontal_decel_m_s2 * tau * tau * heading_of(v0_m_s);
  p.z() -= 0.5 * gravity_m_s2 * tau * tau;
  return p;
}

Eigen::Vector3d BallisticFit::velocity_at(TimeS t, double gravity_m_s2) const {
  const double tau = t - t0_s;
  Eigen::Vector3d v = v0_m_s;
  v.head<2>() -= horizontal_decel_m_s2 * tau * heading_of(v0_m_s);
  v.z() -= gravity_m_s2 * tau;
  return v;
}

namespace {

using Mat6 = kalman::Mat<6>;
using Vec6 = kalman::Vec<6>;

// Pseudo-measurements of the parameters [p0, v0]: row . theta = target,
// 1-sigma sigma. The z0 prior, or the launch point.
struct PriorRow {
  Vec6 row;
  double target;
  double sigma;
};

int prior_rows(const ChipFitOptions& o, TimeS t0, std::array<PriorRow, 3>& rows) {
  if (o.launch) {
    const double tau = o.launch->t_s - t0;  // negative: before the first sighting
    int n = 0;
    for (int axis = 0; axis < 2; ++axis) {
      Vec6 r = Vec6::Zero();
      r(axis) = 1.0;
      r(3 + axis) = tau;
      rows[n++] = PriorRow{r, o.launch->p_F_m(axis), o.launch->sigma_xy_m};
    }
    Vec6 r = Vec6::Zero();
    r(2) = 1.0;
    r(5) = tau;
    rows[n++] = PriorRow{r, o.plane_z_m + 0.5 * o.gravity_m_s2 * tau * tau, o.launch->sigma_z_m};
    return n;
  }
  if (o.z0_prior_sigma_m > 0.0) {
    Vec6 r = Vec6::Zero();
    r(2) = 1.0;
    rows[0] = PriorRow{r, o.plane_z_m, o.z0_prior_sigma_m};
    return 1;
  }
  return 0;
}

// The linear start: each sighting's projection equation times the depth.
bool linear_start(std::span<const GroundSighting> s, TimeS t0, const ChipFitOptions& o, Vec6& theta) {
  Mat6 A = Mat6::Zero();
  Vec6 b = Vec6::Zero();
  for (const GroundSighting& g : s) {
    const double tau = g.t_s - t0;
    const double h = g.p_FC_m.z() - o.plane_z_m;
    if (h <= 0.0) return false;
    const Eigen::Vector2d d = g.g_F_m - g.p_FC_m.head<2>();
    // The equation's error is the sighting's noise times the depth, about h
    // for a ball near the floor: weight 1/h^2 keeps cameras comparable.
    const double w = 1.0 / (h * h);
    for (int axis = 0; axis < 2; ++axis) {
      Vec6 row = Vec6::Zero();
      row(axis) = h;
      row(2) = d(axis);
      row(3 + axis) = h * tau;
      row(5) = d(axis) * tau;
      const double rhs = d(axis) * (g.p_FC_m.z() + 0.5 * o.gravity_m_s2 * tau * tau) + h * g.p_FC_m(axis);
      A.noalias() += w * row * row.transpose();
      b += w * rhs * row;
    }
  }
  std::array<PriorRow, 3> priors;
  const int n_priors = prior_rows(o, t0, priors);
  for (int k = 0; k < n_priors; ++k) {  // scaled like the equations (their error is ~ h sigma, weight 1/h^2)
    const double w = (o.measurement_sigma_m * o.measurement_sigma_m) / (priors[k].sigma * priors[k].sigma);
    A.noalias() += w * priors[k].row * priors[k].row.transpose();
    b += w * priors[k].target * priors[k].row;
  }
  const Eigen::LDLT<Mat6> ldlt(A);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return false;
  theta = ldlt.solve(b);
  if (!theta.allFinite()) return false;
  if (!(o.elevation_sigma_deg > 0.0)) return true;
  // The elevation prior, linearised about this solve's horizontal velocity
  // (or, when that is near zero, the way the sightings moved): v0_z =
  // tan(elevation) (u . v0_xy), its sigma the angle's at a nominal speed.
  Eigen::Vector2d u = theta.segment<2>(3);
  if (u.norm() < 0.3 && s.size() >= 2) u = s.back().g_F_m - s.front().g_F_m;
  if (u.norm() < 1e-9) return true;
  u.normalize();
  const double el = o.elevation_prior_deg * M_PI / 180.0, sel = o.elevation_sigma_deg * M_PI / 180.0;
  const double speed = std::max(theta.segment<2>(3).norm(), 1.0);
  Vec6 row = Vec6::Zero();
  row(3) = -std::tan(el) * u.x();
  row(4) = -std::tan(el) * u.y();
  row(5) = 1.0;
  const double sigma = speed * sel / (std::cos(el) * std::cos(el));
  const double w = (o.measurement_sigma_m * o.measurement_sigma_m) / (sigma * sigma);
  A.noalias() += w * row * row.transpose();
  const Eigen::LDLT<Mat6> with_prior(A);
  if (with_prior.info() != Eigen::Success) return false;
  theta = with_prior.solve(b);
  return theta.allFinite();
}

// The elevation prior's term in a Gauss-Newton pass (chip_fit.h): residual
// prior - atan2(vz, |v_xy|) in radians, and its gradient in theta.
void add_elevation_prior(const Vec6& theta, const ChipFitOptions& o, Mat6& JtJ, Vec6& Jtr, double& chi2) {
  if (!(o.elevation_sigma_deg > 0.0)) return;
  const double vx = theta(3), vy = theta(4), vz = theta(5);
  const double s = std::hypot(vx, vy), q = s * s + vz * vz;
  if (s < 1e-6 || q < 1e-12) return;
  const double sel = o.elevation_sigma_deg * M_PI / 180.0;
  const double w = 1.0 / (sel * sel);
  const double r = o.elevation_prior_deg * M_PI / 180.0 - std::atan2(vz, s);
  Vec6 J = Vec6::Zero();
  J(3) = -vz * vx / (s * q);
  J(4) = -vz * vy / (s * q);
  J(5) = s / q;
  JtJ.noalias() += w * J * J.transpose();
  Jtr += w * r * J;
  chi2 += w * r * r;
}

// fit_ballistic from a linear start already solved.
BallisticFit fit_ballistic_from(std::span<const GroundSighting> s, TimeS t0_s, const ChipFitOptions& o, Vec6 theta) {
  BallisticFit fit;
  fit.t0_s = t0_s;
  fit.n = static_cast<int>(s.size());

  const double inv_var = 1.0 / (o.measurement_sigma_m * o.measurement_sigma_m);
  Mat6 JtJ = Mat6::Zero();
  for (int it = 0; it <= o.gauss_newton_iterations; ++it) {
    JtJ.setZero();
    Vec6 Jtr = Vec6::Zero();
    double chi2 = 0.0;
    for (const GroundSighting& g : s) {
      const ParabolaPoint q = braked_parabola(theta, o.horizontal_decel_m_s2, g.t_s - t0_s, o.gravity_m_s2);
      if (g.p_FC_m.z() - q.p.z() < 0.1) return fit;  // at or above a camera: nonsense
      const Eigen::Vector2d r = g.g_F_m - ground_projection(q.p, g.p_FC_m, o.plane_z_m);
      const Eigen::Matrix<double, 2, 6> J =
          ground_projection_jacobian(q.p, g.p_FC_m, o.plane_z_m) * q.dp.leftCols<6>();
      JtJ.noalias() += inv_var * J.transpose() * J;
      Jtr.noalias() += inv_var * J.transpose() * r;
      chi2 += inv_var * r.squaredNorm();
    }
    std::array<PriorRow, 3> priors;
    const int n_priors = prior_rows(o, t0_s, priors);
    for (int k = 0; k < n_priors; ++k) {
      const double w = 1.0 / (priors[k].sigma * priors[k].sigma);
      const double r = priors[k].target - priors[k].row.dot(theta);
      JtJ.noalias() += w * priors[k].row * priors[k].row.transpose();
      Jtr += w * r * priors[k].row;
      chi2 += w * r * r;
    }
    add_elevation_prior(theta, o, JtJ, Jtr, chi2);
    fit.chi2 = chi2;
    if (it == o.gauss_newton_iterations) break;  // last pass: residual and JtJ at the solution
    const Eigen::LDLT<Mat6> ldlt(JtJ);
    if (ldlt.info() != Eigen::Success) return fit;
    const Vec6 step = ldlt.solve(Jtr);
    if (!step.allFinite()) return fit;
    theta += step;
  }
  const Eigen::LDLT<Mat6> ldlt(JtJ);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-14) return fit;
  fit.covariance = ldlt.solve(Mat6::Identity());
  fit.p0_m = theta.head<3>();
  fit.v0_m_s = theta.tail<3>();
  fit.horizontal_decel_m_s2 = o.horizontal_decel_m_s2;
  fit.ok = fit.covariance.allFinite();
  return fit;
}

}  // namespace

BallisticFit fit_ballistic_from_start(std::span<const GroundSighting> s, TimeS t0_s, const ChipFitOptions& o,
                                      const Eigen::Vector3d& p0_m, const Eigen::Vector3d& v0_m_s) {
  Vec6 theta;
  theta << p0_m, v0_m_s;
  return fit_ballistic_from(s, t0_s, o, theta);
}

BallisticFit fit_ballistic(std::span<const GroundSighting> s, TimeS t0_s, const ChipFitOptions& o) {
  Vec6 theta;
  if (s.size() < 3 || !linear_start(s, t0_s, o, theta)) {  // six unknowns, two equations each
    BallisticFit fit;
    fit.t0_s = t0_s;
    fit.n = static_cast<int>(s.size());
    return fit;
  }
  return fit_ballistic_from(s, t0_s, o, theta);
}


SightingSpan sighting_span(std::span<const GroundSighting> s) {
  SightingSpan span{s.front().t_s, s.front().t_s};
  for (const GroundSighting& g : s) {
    span.first_s = std::min(span.first_s, g.t_s);
    span.last_s = std::max(span.last_s, g.t_s);
  }
  return span;
}

HopFit::Result fit_projected_hop(std::span<const GroundSighting> s, const ChipFitOptions& o, int min_sightings,
                                 double min_span_s, double min_speed_m_s) {
  HopFit::Result result;
  if (static_cast<int>(s.size()) < std::max(min_sightings, 5)) return result;
  const SightingSpan span = sighting_span(s);
  const TimeS t0 = span.first_s;
  if (span.length_s() < min_span_s) return result;
  ChipFitOptions free = o;
  free.launch.reset();
  free.z0_prior_sigma_m = 0.0;
  free.elevation_sigma_deg = 0.0;
  free.horizontal_decel_m_s2 = 0.0;
  const BallisticFit start = fit_ballistic(s, t0, free);
  if (!start.ok || start.v0_m_s.head<2>().norm() < min_speed_m_s) return result;

  using Mat7 = kalman::Mat<7>;
  using Vec7 = kalman::Vec<7>;
  Vec7 theta;
  theta << start.p0_m, start.v0_m_s, 0.0;  // [p0, v0, a]
  const double inv_var = 1.0 / (o.measurement_sigma_m * o.measurement_sigma_m);
  Mat7 JtJ;
  double chi2 = 0.0;
  for (int it = 0; it <= o.gauss_newton_iterations + 2; ++it) {
    JtJ.setZero();
    Vec7 Jtr = Vec7::Zero();
    chi2 = 0.0;
    if (theta.segment<2>(3).norm() < 1e-6) return result;
    for (const GroundSighting& g : s) {
      const ParabolaPoint q = braked_parabola(theta.head<6>(), theta(6), g.t_s - t0, o.gravity_m_s2);
      if (g.p_FC_m.z() - q.p.z() < 0.1) return result;
      const Eigen::Vector2d r = g.g_F_m - ground_projection(q.p, g.p_FC_m, o.plane_z_m);
      const Eigen::Matrix<double, 2, 7> J = ground_projection_jacobian(q.p, g.p_FC_m, o.plane_z_m) * q.dp;
      JtJ.noalias() += inv_var * J.transpose() * J;
      Jtr.noalias() += inv_var * J.transpose() * r;
      chi2 += inv_var * r.squaredNorm();
    }
    if (it == o.gauss_newton_iterations + 2) break;
    const Eigen::LLT<Mat7> llt(JtJ);
    if (llt.info() != Eigen::Success) return result;
    const Vec7 step = llt.solve(Jtr);
    if (!step.allFinite()) return result;
    theta += step;
  }
  const Eigen::LLT<Mat7> llt(JtJ);
  if (llt.info() != Eigen::Success) return result;
  const Mat7 cov = llt.solve(Mat7::Identity());
  const int dof = 2 * static_cast<int>(s.size()) - 7;
  const double scale = std::max(1.0, chi2 / std::max(dof, 1));
  const double var = cov(6, 6) * scale;
  if (!std::isfinite(var) || !(var > 0.0) || !std::isfinite(theta(6))) return result;
  result.ok = true;
  result.decel_m_s2 = theta(6);
  result.cross_accel_m_s2 = 0.0;
  result.variance_m2_s4 = var;
  return result;
}

FlatFit fit_flat(std::span<const GroundSighting> s, TimeS t0_s, const ChipFitOptions& o) {
  FlatFit fit;
  fit.t0_s = t0_s;
  fit.n = static_cast<int>(s.size());
  if (s.size() < 3) return fit;
  // Both axes share one design matrix [1, tau, tau^2 / 2].
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 3, 2> b = Eigen::Matrix<double, 3, 2>::Zero();
  for (const GroundSighting& g : s) {
    const double tau = g.t_s - t0_s;
    const Eigen::Vector3d row(1.0, tau, 0.5 * tau * tau);
    A.noalias() += row * row.transpose();
    b.noalias() += row * g.g_F_m.transpose();
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return fit;
  const Eigen::Matrix<double, 3, 2> c = ldlt.solve(b);
  fit.p0_m = c.row(0).transpose();
  fit.v0_m_s = c.row(1).transpose();
  fit.a_m_s2 = c.row(2).transpose();
  const double inv_var = 1.0 / (o.measurement_sigma_m * o.measurement_sigma_m);
  for (const GroundSighting& g : s) {
    const double tau = g.t_s - t0_s;
    const Eigen::Vector2d m = fit.p0_m + fit.v0_m_s * tau + 0.5 * fit.a_m_s2 * tau * tau;
    fit.chi2 += inv_var * (g.g_F_m - m).squaredNorm();
  }
  fit.ok = std::isfinite(fit.chi2);
  return fit;
}

namespace {

// fit_rolling for one phase assumption: kick_factor times |v0| is the speed
// the ball was kicked with (1: kicked at t0, still sliding; 1 / k_switch:
// already rolling at t0).
FlatFit fit_rolling_phase(std::span<const GroundSighting> s, TimeS t0_s, const BallModelStraightTwoPhase& model,
                          const ChipFitOptions& o, const FlatFit& start, double kick_factor) {
  using Vec4 = kalman::Vec<4>;
  using Mat4 = kalman::Mat<4>;
  Vec4 theta;
  theta << start.p0_m, start.v0_m_s;
  const double inv_var = 1.0 / (o.measurement_sigma_m * o.measurement_sigma_m);
  auto predict = [&](const Vec4& th, double tau) {
    const Eigen::Vector2d v = th.tail<2>();
    return advance_ball(th.head<2>(), v, tau, model, kick_factor * v.norm()).p_m;
  };
  FlatFit fit = start;
  fit.a_m_s2.setZero();
  constexpr double kVelocityStep_m_s = 1e-3;
  for (int it = 0; it <= o.gauss_newton_iterations; ++it) {
    Mat4 JtJ = Mat4::Zero();
    Vec4 Jtr = Vec4::Zero();
    double chi2 = 0.0;
    for (const GroundSighting& g : s) {
      const double tau = g.t_s - t0_s;
      const Eigen::Vector2d m = predict(theta, tau);
      const Eigen::Vector2d r = g.g_F_m - m;
      chi2 += inv_var * r.squaredNorm();
      // The track is the start point plus a motion that depends on v0
      // alone: identity in p0. In v0 the model has kinks (phase switch,
      // stop): numeric.
      Eigen::Matrix<double, 2, 4> J;
      J.leftCols<2>().setIdentity();
      for (int k = 2; k < 4; ++k) {
        Vec4 th = theta;
        th(k) += kVelocityStep_m_s;
        J.col(k) = (predict(th, tau) - m) / kVelocityStep_m_s;
      }
      JtJ.noalias() += inv_var * J.transpose() * J;
      Jtr.noalias() += inv_var * J.transpose() * r;
    }
    fit.chi2 = chi2;
    if (it == o.gauss_newton_iterations) break;
    const Eigen::LDLT<Mat4> ldlt(JtJ);
    if (ldlt.info() != Eigen::Success) break;
    const Vec4 step = ldlt.solve(Jtr);
    if (!step.allFinite()) break;
    theta += step;
  }
  fit.p0_m = theta.head<2>();
  fit.v0_m_s = theta.tail<2>();
  fit.ok = std::isfinite(fit.chi2);
  return fit;
}

}  // namespace

namespace {

// 1-sigma of the slide deceleration from the chi2's curvature about its
// minimum at best: chi2(a) ~ chi2(best) + (a - best)^2 / sigma^2, so the
// mean rise over a step h each side is h^2 / sigma^2. The step is wide
// (1 m/s^2): the chi2 is not smooth on a finer scale (the slide's end falls
// between sightings). Scaled by chi2 per degree of freedom when the noise
// is worse than measurement_sigma_m says (p0, v0 and a: 5 parameters).
template <typename Chi2>
double slide_sigma(const Chi2& chi2, double best, const FlatFit& at_best, double lo, double hi) {
  constexpr double kStep_m_s2 = 1.0;
  if (!at_best.ok) return std::numeric_limits<double>::infinity();
  const double a_lo = std::max(best - kStep_m_s2, lo), a_hi = std::min(best + kStep_m_s2, hi);
  // Against a search bound, one side only: the rise is measured there.
  double rise = 0.0, step2 = 0.0;
  int sides = 0;
  for (const double a : {a_lo, a_hi}) {
    const double h = a - best;
    if (std::abs(h) < 1e-6) continue;
    const double c = chi2(a);
    if (!std::isfinite(c)) continue;  // no fit there: says nothing of the curvature
    rise += c - at_best.chi2;
    step2 += h * h;
    ++sides;
  }
  if (sides == 0 || !(rise > 0.0)) return std::numeric_limits<double>::infinity();
  const int dof = 2 * at_best.n - 5;
  const double noise_scale = dof > 0 ? std::max(at_best.chi2 / dof, 1.0) : 1.0;
  return std::sqrt(step2 / rise * noise_scale);
}

}  // namespace

SlideFit fit_slide_acceleration(std::span<const GroundSighting> s, TimeS t0_s,
                                const BallModelStraightTwoPhase& model, const ChipFitOptions& o, double lo,
                                double hi) {
  const FlatFit start = fit_flat(s, t0_s, o);
  auto fit_at = [&](double a) {
    BallModelStraightTwoPhase m = model;
    m.acc_slide_m_s2 = a;
    return fit_rolling_phase(s, t0_s, m, o, start, 1.0);
  };
  auto chi2 = [&](double a) {
    const FlatFit f = fit_at(a);
    return f.ok ? f.chi2 : std::numeric_limits<double>::infinity();
  };
  const double inf = std::numeric_limits<double>::infinity();
  if (!start.ok) return {0.5 * (lo + hi), inf, start};
  // chi2 of the slide deceleration is unimodal over the plausible range.
  const double best = golden_section_minimum(chi2, lo, hi, 18);  // [-30, -0.5] to ~0.05 m/s^2
  const FlatFit at_best = fit_at(best);
  return {best, slide_sigma(chi2, best, at_best, lo, hi), at_best};
}

SlideFit fit_slide_from_kick(std::span<const GroundSighting> s, const Eigen::Vector2d& p_kick_m, TimeS t_before_s,
                             TimeS t_first_s, const BallModelStraightTwoPhase& model, const ChipFitOptions& o,
                             double lo, double hi) {
  SlideFit slide = fit_slide_acceleration(s, t_first_s, model, o, lo, hi);
  const double earliest = std::min(t_before_s, t_first_s);
  TimeS t_start = t_first_s;
  // Each pass: how far the track's start (p0 at t_start) still is beyond
  // the kick point along its velocity, and how long the ball took for it
  // at its speed there, slowing at the fitted slide (which it was, faster
  // before): d = s h - a h^2 / 2 backwards, a < 0.
  constexpr int kPasses = 2;
  for (int pass = 0; pass < kPasses && slide.fit.ok; ++pass) {
    const Eigen::Vector2d v = slide.fit.v0_m_s;
    const double speed = v.norm();
    if (speed < 1e-3) break;
    const double d = (slide.fit.p0_m - p_kick_m).dot(v / speed);
    const double a = -std::min(slide.acc_slide_m_s2, -1e-3);  // > 0
    const double h = d > 0.0 ? (std::sqrt(speed * speed + 2.0 * a * d) - speed) / a : d / speed;
    const TimeS t_next = std::clamp(t_start - h, earliest, t_first_s);
    if (std::abs(t_next - t_start) < 1e-5) break;
    t_start = t_next;
    slide = fit_slide_acceleration(s, t_start, model, o, lo, hi);
  }
  return slide;
}

KickedSlideFit fit_kicked_slide(std::span<const GroundSighting> s, TimeS t0_s, const BallModelStraightTwoPhase& model,
                                const ChipFitOptions& o, double slide_sigma_m_s2, int search_iterations) {
  KickedSlideFit out;
  out.acc_slide_m_s2 = model.acc_slide_m_s2;
  const FlatFit start = fit_flat(s, t0_s, o);
  out.fit = start;
  if (!start.ok || !(slide_sigma_m_s2 > 0.0)) return out;
  const double a0 = model.acc_slide_m_s2;
  auto fit_at = [&](double a) {
    BallModelStraightTwoPhase m = model;
    m.acc_slide_m_s2 = a;
    FlatFit f = fit_rolling_phase(s, t0_s, m, o, start, 1.0);
    const double u = (a - a0) / slide_sigma_m_s2;
    f.chi2 += u * u;
    return f;
  };
  auto cost = [&](double a) {
    const FlatFit f = fit_at(a);
    return f.ok ? f.chi2 : std::numeric_limits<double>::infinity();
  };
  // Slower than -0.5 m/s^2 it is no slide; beyond 3 sigma the prior rules.
  double lo = a0 - 3.0 * slide_sigma_m_s2, hi = std::min(a0 + 3.0 * slide_sigma_m_s2, -0.5);
  if (!(lo < hi)) lo = hi - 1.0;
  out.acc_slide_m_s2 = search_iterations > 0 ? golden_section_minimum(cost, lo, hi, search_iterations) : a0;
  out.fit = fit_at(out.acc_slide_m_s2);
  return out;
}

FlatFit fit_rolling(std::span<const GroundSighting> s, TimeS t0_s, const BallModelStraightTwoPhase& model,
                    const ChipFitOptions& o) {
  const FlatFit start = fit_flat(s, t0_s, o);
  if (!start.ok) return start;
  // The watch may start on a ball kicked long before (a new hypothesis, a
  // bounce off a robot): it may be sliding or rolling already. The floor
  // hypothesis is the better of the two.
  const FlatFit sliding = fit_rolling_phase(s, t0_s, model, o, start, 1.0);
  const double k = model.k_switch > 0.05 ? model.k_switch : 1.0;
  const FlatFit rolling = fit_rolling_phase(s, t0_s, model, o, start, 1.0 / k + 1e-9);
  if (!sliding.ok) return rolling;
  if (!rolling.ok) return sliding;
  return rolling.chi2 < sliding.chi2 ? rolling : sliding;
}

ChipDecision detect_chip(std::span<const GroundSighting> s, const ChipFitOptions& fit_options,
                         const ChipDetectOptions& o, const BallModelStraightTwoPhase* rolling) {
  ChipDecision d;
  if (s.empty()) return d;
  const SightingSpan span = sighting_span(s);
  const TimeS t_first = span.first_s, t_last = span.last_s;
  // Kicked from a known point just before the first sighting: the stiffer
  // floor hypothesis, and fewer sightings needed.
  const bool kicked = rolling && fit_options.launch && o.kicked_floor && o.slide_sigma_m_s2 > 0.0 &&
                      t_first - fit_options.launch->t_s <= o.max_launch_gap_s;
  if (static_cast<int>(s.size()) < (kicked ? o.min_sightings_launched : o.min_sightings)) return d;
  if (t_last - t_first < o.min_span_s) return d;
  // The parabola first: a ball on the floor almost always fails its own
  // tests (no upward speed), and the floor fit, the dearer of the two with
  // the rolling model, is then not needed. The linear start alone says so
  // for most: it is a consistent estimate, close to the final one.
  Vec6 start;
  if (s.size() < 3 || !linear_start(s, t_first, fit_options, start) || start(5) < 0.5 * o.min_vz_m_s) return d;
  d.ballistic = fit_ballistic_from(s, t_first, fit_options, start);
  if (!d.ballistic.ok) return d;
  const double vz = d.ballistic.v0_m_s.z();
  const double vz_sigma = std::sqrt(std::max(d.ballistic.covariance(5, 5), 0.0));
  const int dof = 2 * d.ballistic.n - 6 + (fit_options.launch ? 3 : (fit_options.z0_prior_sigma_m > 0.0 ? 1 : 0)) +
                  (fit_options.elevation_sigma_deg > 0.0 ? 1 : 0);
  const double apex = d.ballistic.p0_m.z() + vz * vz / (2.0 * fit_options.gravity_m_s2);
  const double vz_sigmas = kicked ? o.min_vz_sigmas_launched : o.min_vz_sigmas;
  const bool plausible = vz >= o.min_vz_m_s && vz >= vz_sigmas * vz_sigma && dof > 0 &&
                         d.ballistic.chi2 <= o.max_chi2_per_dof * dof &&
                         d.ballistic.p0_m.z() > fit_options.plane_z_m - 0.05 && apex <= o.max_apex_m;
  if (!plausible) return d;
  if (kicked)
    d.flat = fit_kicked_slide(s, t_first, *rolling, fit_options, o.slide_sigma_m_s2, o.slide_search_iterations).fit;
  else
    d.flat = rolling ? fit_rolling(s, t_first, *rolling, fit_options) : fit_flat(s, t_first, fit_options);
  d.chip = d.flat.ok && d.flat.chi2 - d.ballistic.chi2 >= o.min_chi2_gain;
  return d;
}

ChipDecision DetectChipMemo::operator()(std::span<const GroundSighting> sightings, const ChipFitOptions& fit,
                                        const ChipDetectOptions& o, const BallModelStraightTwoPhase* rolling) {
  ++calls_;
  for (const Entry& e : entries_) {
    if (!e.used || e.sightings.size() != sightings.size() || !(e.fit == fit) || !(e.o == o)) continue;
    if (e.rolling.has_value() != (rolling != nullptr) || (rolling && !(*e.rolling == *rolling))) continue;
    if (!std::equal(sightings.begin(), sightings.end(), e.sightings.begin())) continue;
    ++hits_;
    return e.decision;
  }
  Entry& e = entries_[next_];
  next_ = (next_ + 1) % kEntries;
  e.sightings.assign(sightings.begin(), sightings.end());
  e.fit = fit;
  e.o = o;
  e.rolling = rolling ? std::optional<BallModelStraightTwoPhase>(*rolling) : std::nullopt;
  e.decision = detect_chip(sightings, fit, o, rolling);
  e.used = true;
  return e.decision;
}

}  // namespace vigil
