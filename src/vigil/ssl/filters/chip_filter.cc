#include "vigil/ssl/filters/chip_filter.h"

#include "vigil/ssl/filters/ground_projection.h"

#include <algorithm>
#include <cmath>

namespace vigil {
namespace {

constexpr double kDragStep_s = 1.0 / 60.0;

// Time until a centre at height z (above the contact height, by dz) moving
// up at vz comes down to the contact height; +inf if it never does.
double time_to_contact(double dz, double vz, double g) {
  const double disc = vz * vz + 2.0 * g * std::max(dz, 0.0);
  return (vz + std::sqrt(disc)) / g;
}

// Horizontal speed kept by the bounce after `hops` earlier floor contacts.
double damping_xy(const BallModelChipFixedLoss& model, int hops) {
  return hops == 0 ? model.damping_xy_first_hop : model.damping_xy_other_hops;
}

// A constant deceleration against the horizontal velocity v, over a step of
// h: no more than stops the ball within the step (it does not turn back).
Eigen::Vector2d horizontal_deceleration(const Eigen::Vector2d& v, double decel_m_s2, double h) {
  const double s = v.norm();
  if (!(decel_m_s2 > 0.0) || s <= 1e-9) return Eigen::Vector2d::Zero();
  return -v / s * std::min(decel_m_s2, s / std::max(h, 1e-9));
}

// Free flight over dt: gravity, quadratic air drag a = -k |v| v (k per
// metre), a constant horizontal deceleration, white-acceleration noise. The drag is integrated in steps of at
// most a frame (k |v| dt stays below a few per cent) by the midpoint rule; the covariance takes
// the constant-velocity Jacobian, the drag's own being a small correction.
void flight_step(kalman::Vec<6>& x, kalman::Mat<6>* P, double dt, const ChipFilterOptions& o) {
  const double g = o.gravity_m_s2;
  if (o.drag_per_m > 0.0 || o.horizontal_decel_m_s2 > 0.0) {
    const int steps = std::max(1, static_cast<int>(std::ceil(dt / kDragStep_s)));
    const double h = dt / steps;
    auto accel = [&](const Eigen::Vector3d& v) {
      Eigen::Vector3d a = -o.drag_per_m * v.norm() * v;
      a.head<2>() += horizontal_deceleration(v.head<2>(), o.horizontal_decel_m_s2, h);
      a.z() -= g;
      return a;
    };
    for (int k = 0; k < steps; ++k) {  // midpoint rule: second order in h
      const Eigen::Vector3d v = x.tail<3>();
      const Eigen::Vector3d a = accel(v + 0.5 * h * accel(v));
      x.head<3>() += v * h + 0.5 * a * h * h;
      x.tail<3>() += a * h;
    }
  } else {
    x.head<3>() += x.tail<3>() * dt;
    x(2) -= 0.5 * g * dt * dt;
    x(5) -= g * dt;
  }
  if (P) {
    const double q = o.accel_sigma_m_s2 * o.accel_sigma_m_s2;
    kalman::predict_covariance_cv<3>(*P, dt, kalman::white_acceleration_q_cv<3>(kalman::Vec<3>(q, q, q), dt));
  }
}

}  // namespace

void ChipFilter::reset_flight(TimeS t, double contact_z_m) {
  contact_z_m_ = contact_z_m;
  t_ = t;
  hops_ = 0;
  landed_ = false;
  impact_vz_m_s_ = 0.0;
  impact_speed_xy_m_s_ = 0.0;
  t_bounce_s_ = t;
}

void ChipFilter::init(const BallisticFit& fit, TimeS t, double contact_z_m, const BallModelChipFixedLoss& model,
                      const ChipFilterOptions& o) {
  reset_flight(fit.t0_s, contact_z_m);
  start_from(fit, t, model, o);
}

void ChipFilter::start_from(const BallisticFit& fit, TimeS t, const BallModelChipFixedLoss& model,
                            const ChipFilterOptions& o) {
  t_ = fit.t0_s;
  x_ << fit.p0_m, fit.v0_m_s;
  P_ = fit.covariance;
  // A fit can start a little below the floor (noise on a low kick): the
  // flight starts on it.
  x_(2) = std::max(x_(2), contact_z_m_);
  predict(t, model, o);
}

void ChipFilter::refit(const BallisticFit& fit, TimeS t, const BallModelChipFixedLoss& model,
                       const ChipFilterOptions& o) {
  landed_ = false;
  start_from(fit, t, model, o);
}

ChipFilter::Motion ChipFilter::advance(const Motion& m0, TimeS t0, double dt, const BallModelChipFixedLoss& model,
                                       const ChipFilterOptions& o, bool with_covariance) const {
  Motion m = m0;
  const double g = o.gravity_m_s2;
  int guard = 0;
  while (dt > 0.0 && guard++ < 64) {
    if (m.landed) {  // on the floor: straight on until the rolling filter takes over
      flight_step(m.x, with_covariance ? &m.P : nullptr, dt, o);
      m.x(2) = contact_z_m_;
      m.x(5) = 0.0;
      break;
    }
    const double t_hit = time_to_contact(m.x(2) - contact_z_m_, m.x(5), g);
    if (!(t_hit < dt)) {
      flight_step(m.x, with_covariance ? &m.P : nullptr, dt, o);
      break;
    }
    flight_step(m.x, with_covariance ? &m.P : nullptr, t_hit, o);
    dt -= t_hit;
    t0 += t_hit;
    m.t_bounce = t0;
    m.impact_speed_xy = m.x.segment<2>(3).norm();
    // The bounce.
    const double kept_xy = damping_xy(model, m.hops);
    m.impact_vz = m.x(5);
    m.x(2) = contact_z_m_;
    m.x.segment<2>(3) *= kept_xy;
    m.x(5) = -model.damping_z * m.x(5);
    ++m.hops;
    if (with_covariance) {
      Mat6 F = Mat6::Identity();
      F(3, 3) = F(4, 4) = kept_xy;
      F(5, 5) = -model.damping_z;
      F(2, 2) = 0.0;  // the height at contact is known
      m.P = F * m.P * F.transpose();
      const double s2 = o.bounce_velocity_sigma_m_s * o.bounce_velocity_sigma_m_s;
      m.P(3, 3) += s2;
      m.P(4, 4) += s2;
      m.P(5, 5) += s2;
      m.P(2, 2) += 1e-6;
    }
    const double apex = m.x(5) * m.x(5) / (2.0 * g);
    if (apex < o.min_hop_height_m) {
      m.landed = true;
      m.x(5) = 0.0;
    }
  }
  return m;
}

void ChipFilter::predict(TimeS t, const BallModelChipFixedLoss& model, const ChipFilterOptions& o) {
  const double dt = t - t_;
  if (dt <= 0.0) return;
  Motion m{x_, P_, hops_, landed_, impact_vz_m_s_, impact_speed_xy_m_s_, t_bounce_s_};
  m = advance(m, t_, dt, model, o, true);
  x_ = m.x;
  P_ = 0.5 * (m.P + m.P.transpose());
  t_bounce_s_ = m.t_bounce;
  hops_ = m.hops;
  landed_ = m.landed;
  impact_vz_m_s_ = m.impact_vz;
  impact_speed_xy_m_s_ = m.impact_speed_xy;
  t_ = t;
}

ChipFilter::Vec6 ChipFilter::peek(TimeS t, const BallModelChipFixedLoss& model, const ChipFilterOptions& o) const {
  if (t <= t_) return x_;
  Motion m{x_, P_, hops_, landed_, impact_vz_m_s_, impact_speed_xy_m_s_, t_bounce_s_};
  return advance(m, t_, t - t_, model, o, false).x;
}

kalman::Mat<4> ChipFilter::planar_covariance() const {
  constexpr int kIdx[4] = {0, 1, 3, 4};  // x, y, vx, vy of [p (3), v (3)]
  kalman::Mat<4> P4;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b) P4(a, b) = P_(kIdx[a], kIdx[b]);
  return P4;
}

ChipFilter::Landing ChipFilter::landing(const BallModelChipFixedLoss& model, const ChipFilterOptions& o) const {
  Landing l{t_, x_.head<2>(), x_.segment<2>(3)};
  if (landed_) return l;
  const double g = o.gravity_m_s2;
  double z = x_(2) - contact_z_m_, vz = x_(5);
  int hops = hops_;
  for (int guard = 0; guard < 64; ++guard) {
    const double dt = time_to_contact(z, vz, g);
    l.t_s += dt;
    l.p_m += l.v_m_s * dt;
    l.v_m_s *= damping_xy(model, hops);
    vz = -model.damping_z * (vz - g * dt);
    z = 0.0;
    ++hops;
    if (vz * vz / (2.0 * g) < o.min_hop_height_m) break;
  }
  return l;
}

kalman::Innovation<2> ChipFilter::innovation(const Eigen::Vector2d& g_F_m, const Eigen::Vector3d& c_F_m,
                                             double weight, const ChipFilterOptions& o) const {
  kalman::Mat<2, 6> H = kalman::Mat<2, 6>::Zero();
  H.leftCols<3>() = ground_projection_jacobian(x_.head<3>(), c_F_m, contact_z_m_);
  const double s2 = o.measurement_sigma_m * o.measurement_sigma_m / std::max(weight, 1e-3);
  return kalman::innovation<6, 2>(g_F_m - ground_projection(x_.head<3>(), c_F_m, contact_z_m_), P_, H,
                                  s2 * kalman::Mat<2>::Identity());
}

void ChipFilter::init_state(const Vec6& x, const Mat6& P, TimeS t, double contact_z_m) {
  reset_flight(t, contact_z_m);
  x_ = x;
  P_ = 0.5 * (P + P.transpose());
  keep_above_floor();
}

void ChipFilter::keep_above_floor() {
  if (landed_) {  // rolling: the height is the floor's
    x_(2) = contact_z_m_;
    x_(5) = 0.0;
  } else if (x_(2) < contact_z_m_) {
    x_(2) = contact_z_m_;
  }
}

void ChipFilter::update(const Eigen::Vector3d& c_F_m, const kalman::Innovation<2>& in) {
  kalman::Mat<2, 6> H = kalman::Mat<2, 6>::Zero();
  H.leftCols<3>() = ground_projection_jacobian(x_.head<3>(), c_F_m, contact_z_m_);
  kalman::apply_update<6, 2>(x_, P_, H, in);
  keep_above_floor();
}

namespace {
const kalman::Mat<3, 6>& point_jacobian() {
  static const kalman::Mat<3, 6> H = (kalman::Mat<3, 6>() << kalman::Mat<3>::Identity(), kalman::Mat<3>::Zero()).finished();
  return H;
}
}  // namespace

kalman::Innovation<3> ChipFilter::innovation_point(const Eigen::Vector3d& p_F_m, double weight,
                                                   const ChipFilterOptions& o) const {
  const double s2 = o.point_sigma_m * o.point_sigma_m / std::max(weight, 1e-3);
  return kalman::innovation<6, 3>(p_F_m - x_.head<3>(), P_, point_jacobian(), s2 * kalman::Mat<3>::Identity());
}

void ChipFilter::update_point(const kalman::Innovation<3>& in) {
  kalman::apply_update<6, 3>(x_, P_, point_jacobian(), in);
  keep_above_floor();
}

}  // namespace vigil
