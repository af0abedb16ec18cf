#include "vigil/filters/ballistic_filter.h"

#include <algorithm>
#include <cmath>

namespace vigil {
namespace {

using Vec6 = kalman::Vec<6>;
using Mat6 = kalman::Mat<6>;

// Drag steps: short enough that RK4's error (dt^5) stays far below a
// micrometre for any juggling speed.
constexpr double kMaxDragStepS = 0.002;

Vec6 flight_derivative(const Vec6& x, const Eigen::Vector3d& g, double k) {
  Vec6 d;
  const Eigen::Vector3d v = x.tail<3>();
  d.head<3>() = v;
  d.tail<3>() = g - k * v.norm() * v;
  return d;
}

}  // namespace

void BallisticFilter::init(double t_s, const Eigen::Vector3d& p_m, const Eigen::Matrix3d& P_p,
                           const Eigen::Vector3d& v_m_s, double velocity_sigma_m_s) {
  s_.t_s = t_s;
  s_.x << p_m, v_m_s;
  s_.P.setZero();
  s_.P.topLeftCorner<3, 3>() = P_p;
  s_.P.bottomRightCorner<3, 3>() =
      Eigen::Matrix3d::Identity() * velocity_sigma_m_s * velocity_sigma_m_s;
}

void BallisticFilter::propagate(const BallisticFilterOptions& o, BallisticState& s, double dt) {
  if (dt <= 0.0) return;
  const double q = o.accel_sigma_m_s2 * o.accel_sigma_m_s2;
  if (o.drag_per_m <= 0.0) {
    s.x.head<3>() += s.x.tail<3>() * dt + 0.5 * dt * dt * o.gravity_m_s2;
    s.x.tail<3>() += dt * o.gravity_m_s2;
    kalman::predict_covariance_cv<3>(s.P, dt, kalman::white_acceleration_q_cv<3>(
                                                  Eigen::Vector3d::Constant(q), dt));
    return;
  }
  const int steps = std::max(1, static_cast<int>(std::ceil(dt / kMaxDragStepS)));
  const double h = dt / steps;
  const double k = o.drag_per_m;
  for (int i = 0; i < steps; ++i) {
    // Linearised transition of this step, from the drag's Jacobian at its
    // start: d(a)/d(v) = -k (|v| I + v v^T / |v|).
    const Eigen::Vector3d v = s.x.tail<3>();
    const double speed = v.norm();
    Eigen::Matrix3d A = -k * speed * Eigen::Matrix3d::Identity();
    if (speed > 1e-9) A -= k * v * v.transpose() / speed;
    Mat6 F = Mat6::Identity();
    F.topRightCorner<3, 3>() = h * Eigen::Matrix3d::Identity() + 0.5 * h * h * A;
    F.bottomRightCorner<3, 3>() += h * A + 0.5 * h * h * A * A;
    // Mean by RK4.
    const Vec6 k1 = flight_derivative(s.x, o.gravity_m_s2, k);
    const Vec6 k2 = flight_derivative(s.x + 0.5 * h * k1, o.gravity_m_s2, k);
    const Vec6 k3 = flight_derivative(s.x + 0.5 * h * k2, o.gravity_m_s2, k);
    const Vec6 k4 = flight_derivative(s.x + h * k3, o.gravity_m_s2, k);
    s.x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    s.P = F * s.P * F.transpose() +
          kalman::white_acceleration_q_cv<3>(Eigen::Vector3d::Constant(q), h);
    s.P = 0.5 * (s.P + s.P.transpose());
  }
}

void BallisticFilter::predict(double t_s) {
  if (!(t_s > s_.t_s)) return;
  propagate(o_, s_, t_s - s_.t_s);
  s_.t_s = t_s;
}

BallisticState BallisticFilter::peek(double t_s) const {
  BallisticState s = s_;
  if (t_s > s.t_s) {
    propagate(o_, s, t_s - s.t_s);
    s.t_s = t_s;
  }
  return s;
}

std::optional<kalman::Innovation<2>> BallisticFilter::pixel_innovation(
    const PinholeCamera& camera, const Eigen::Vector2d& pixel, const Eigen::Matrix2d& R_px2) const {
  const auto predicted = camera.project(s_.position());
  if (!predicted) return std::nullopt;
  kalman::Mat<2, 6> H = kalman::Mat<2, 6>::Zero();
  H.leftCols<3>() = camera.projection_jacobian(s_.position());
  return kalman::innovation<6, 2>(pixel - *predicted, s_.P, H, R_px2);
}

void BallisticFilter::apply_pixel_update(const PinholeCamera& camera, const Eigen::Matrix2d& R_px2,
                                         const kalman::Innovation<2>& in) {
  kalman::Mat<2, 6> H = kalman::Mat<2, 6>::Zero();
  H.leftCols<3>() = camera.projection_jacobian(s_.position());
  kalman::apply_update<6, 2>(s_.x, s_.P, H, R_px2, in);
}

kalman::Innovation<3> BallisticFilter::position_innovation(const Eigen::Vector3d& z_m,
                                                           const Eigen::Matrix3d& R_m2) const {
  kalman::Mat<3, 6> H = kalman::Mat<3, 6>::Zero();
  H.leftCols<3>().setIdentity();
  return kalman::innovation<6, 3>(z_m - s_.position(), s_.P, H, R_m2);
}

void BallisticFilter::apply_position_update(const Eigen::Matrix3d& R_m2,
                                            const kalman::Innovation<3>& in) {
  kalman::Mat<3, 6> H = kalman::Mat<3, 6>::Zero();
  H.leftCols<3>().setIdentity();
  kalman::apply_update<6, 3>(s_.x, s_.P, H, R_m2, in);
}

void BallisticFilter::apply_impact(const std::optional<StrikingBody>& body) {
  // The velocity after an impact is (nearly) independent of the one before:
  // the cross-covariance with the position is dropped with it.
  double sigma = o_.unknown_impact_velocity_sigma_m_s;
  if (body) {
    // Restitution along the body's motion (a bat moves along its face's
    // normal): the relative normal velocity reverses and loses (1 - e);
    // the tangential part is kept.
    const Eigen::Vector3d v_body = body->velocity_m_s;
    const double body_speed = v_body.norm();
    Eigen::Vector3d n = body_speed > 1e-6 ? Eigen::Vector3d(v_body / body_speed)
                                          : Eigen::Vector3d(0.0, 0.0, 1.0);
    const Eigen::Vector3d v_rel = s_.velocity() - v_body;
    const double v_n = v_rel.dot(n);
    if (v_n < 0.0) {  // approaching: otherwise there is nothing to reverse
      s_.x.tail<3>() = v_body + v_rel - (1.0 + o_.restitution) * v_n * n;
    }
    sigma = o_.impact_velocity_sigma_m_s;
  }
  s_.P.topRightCorner<3, 3>().setZero();
  s_.P.bottomLeftCorner<3, 3>().setZero();
  s_.P.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * sigma * sigma;
}

}  // namespace vigil
