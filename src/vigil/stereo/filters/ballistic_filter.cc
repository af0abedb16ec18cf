#include "vigil/stereo/filters/ballistic_filter.h"

#include <algorithm>
#include <Eigen/Cholesky>
#include <unsupported/Eigen/MatrixFunctions>
#include <cmath>
#include <numbers>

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

double log_gaussian(double nis, double det_S, int dims) {
  return -0.5 * nis - 0.5 * (dims * std::log(2.0 * std::numbers::pi) + std::log(std::max(det_S, 1e-300)));
}

// A model whose prediction is behind the camera cannot explain the centroid.
constexpr double kImpossibleLogLikelihood = -1e6;

}  // namespace

ExposureModel exposure_model_for_impact(double t_mid_s, double exposure_s, double t_impact_s,
                                        const Eigen::Vector3d& v_before_m_s, const Eigen::Vector3d& v_after_m_s) {
  ExposureModel e;
  const double half = 0.5 * exposure_s;
  const double d = t_impact_s - t_mid_s;
  if (!(exposure_s > 0.0) || !(std::abs(d) < half)) return e;
  // Average of (v_far - v_near)(t - t_impact) over the far part [t_impact,
  // t_impact + L] of the exposure, divided by e: (v_far - v_near) L^2 / (2e).
  e.sigma_m = (v_after_m_s - v_before_m_s).norm() * exposure_s / 16.0;
  if (d <= 0.0) {  // the state is after the impact: the far part is before it
    const double L = t_impact_s - (t_mid_s - half);
    const double w = L * L / (2.0 * exposure_s);
    e.velocity_gain_s = w;
    e.offset_m = -w * v_before_m_s;
  } else {  // the state is before the impact: the far part is after it
    const double L = t_mid_s + half - t_impact_s;
    e.offset_m = L * L / (2.0 * exposure_s) * (v_after_m_s - v_before_m_s);
  }
  return e;
}

bool HeldModelOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = "HeldModelOptions: " + what;
    return false;
  };
  if (!enabled) return true;
  if (!(accel_sigma_m_s2 > 0.0)) return fail("accel_sigma_m_s2 must be > 0");
  if (!std::isfinite(velocity_time_constant_s)) return fail("velocity_time_constant_s must be finite");
  if (!(mean_flight_s > 0.0) || !(mean_held_s > 0.0)) return fail("mean_flight_s and mean_held_s must be > 0");
  if (!(initial_held_probability >= 0.0 && initial_held_probability <= 1.0))
    return fail("initial_held_probability must be in [0, 1]");
  if (!(min_probability >= 0.0 && min_probability < 0.5)) return fail("min_probability must be in [0, 0.5)");
  if (!(gate_min_probability >= 0.0 && gate_min_probability <= 0.5))
    return fail("gate_min_probability must be in [0, 0.5]");
  if (!(jerk_sigma_m_s3 >= 0.0) || !std::isfinite(jerk_sigma_m_s3)) return fail("jerk_sigma_m_s3 must be >= 0");
  if (!(initial_accel_sigma_m_s2 >= 0.0) || !std::isfinite(initial_accel_sigma_m_s2))
    return fail("initial_accel_sigma_m_s2 must be >= 0");
  return true;
}

bool QuietFlightOptions::IsValid(std::string* error) const {
  if (!enabled) return true;
  if (!(accel_sigma_m_s2 > 0.0) || !(mean_quiet_s > 0.0) || !(mean_disturbed_s > 0.0)) {
    if (error) *error = "QuietFlightOptions: accel_sigma_m_s2, mean_quiet_s and mean_disturbed_s must be > 0";
    return false;
  }
  return true;
}

void BallisticFilter::setup_modes() {
  modes_ = 1;
  kind_[0] = Kind::kFlight;
  accel_sigma_[0] = o_.accel_sigma_m_s2;
  if (o_.held.enabled) {
    held_mode_ = modes_++;
    kind_[static_cast<std::size_t>(held_mode_)] = Kind::kHeld;
  }
  if (o_.quiet.enabled) {
    quiet_mode_ = modes_++;
    kind_[static_cast<std::size_t>(quiet_mode_)] = Kind::kFlight;
    accel_sigma_[static_cast<std::size_t>(quiet_mode_)] = o_.quiet.accel_sigma_m_s2;
  }
}

void BallisticFilter::init(double t_s, const Eigen::Vector3d& p_m, const Eigen::Matrix3d& P_p,
                           const Eigen::Vector3d& v_m_s, double velocity_sigma_m_s) {
  s_.t_s = t_s;
  s_.x << p_m, v_m_s;
  s_.P.setZero();
  s_.P.topLeftCorner<3, 3>() = P_p;
  s_.P.bottomRightCorner<3, 3>() =
      Eigen::Matrix3d::Identity() * velocity_sigma_m_s * velocity_sigma_m_s;
  if (!imm()) return;
  m_.fill(s_);
  mu_.fill(0.0);
  held_a_ = HeldAcceleration{};
  if (held_accelerates())
    held_a_.P_aa = Eigen::Matrix3d::Identity() * o_.held.initial_accel_sigma_m_s2 * o_.held.initial_accel_sigma_m_s2;
  double flying = 1.0;
  if (held_mode_ >= 0) {
    const double h = std::clamp(o_.held.initial_held_probability, o_.held.min_probability,
                                1.0 - o_.held.min_probability);
    mu_[static_cast<std::size_t>(held_mode_)] = h;
    flying = 1.0 - h;
  }
  // A fresh track's velocity is a guess: it starts disturbed, the
  // likelihoods make it quiet once its flight fits.
  if (quiet_mode_ >= 0) {
    const double q = min_probability();
    mu_[static_cast<std::size_t>(quiet_mode_)] = q;
    flying -= q;
  }
  mu_[0] = flying;
}

void BallisticFilter::propagate_held(const HeldModelOptions& o, BallisticState& s, double dt) {
  if (dt <= 0.0) return;
  const double q = o.accel_sigma_m_s2 * o.accel_sigma_m_s2;
  const double tau = o.velocity_time_constant_s;
  if (!(tau > 0.0)) {  // constant velocity
    s.x.head<3>() += s.x.tail<3>() * dt;
    kalman::predict_covariance_cv<3>(s.P, dt, kalman::white_acceleration_q_cv<3>(Eigen::Vector3d::Constant(q), dt));
    return;
  }
  // Integrated Ornstein-Uhlenbeck velocity, per axis: F = [1 b; 0 a] and the
  // exact discrete noise of dv = -v / tau dt + sqrt(q) dW.
  const double x = dt / tau;
  const double a = std::exp(-x);
  const double b = tau * (1.0 - a);
  double qpp = q * tau * tau * tau / 2.0 * (2.0 * x - 3.0 + 4.0 * a - a * a);
  if (x < 1e-3) qpp = q * dt * dt * dt / 3.0;  // the closed form cancels
  const double qpv = q * tau * tau / 2.0 * (1.0 - a) * (1.0 - a);
  const double qvv = q * tau / 2.0 * (1.0 - a * a);
  s.x.head<3>() += b * s.x.tail<3>();
  s.x.tail<3>() *= a;
  Mat6 F = Mat6::Identity();
  F.topRightCorner<3, 3>() = b * Eigen::Matrix3d::Identity();
  F.bottomRightCorner<3, 3>() = a * Eigen::Matrix3d::Identity();
  Mat6 Q = Mat6::Zero();
  Q.topLeftCorner<3, 3>() = qpp * Eigen::Matrix3d::Identity();
  Q.topRightCorner<3, 3>() = qpv * Eigen::Matrix3d::Identity();
  Q.bottomLeftCorner<3, 3>() = qpv * Eigen::Matrix3d::Identity();
  Q.bottomRightCorner<3, 3>() = qvv * Eigen::Matrix3d::Identity();
  s.P = F * s.P * F.transpose() + Q;
  s.P = 0.5 * (s.P + s.P.transpose());
}

void BallisticFilter::propagate_held_accelerating(double dt) {
  if (dt <= 0.0) return;
  BallisticState& s = m_[static_cast<std::size_t>(held_mode_)];
  // The joint [p, v, a] under constant acceleration with white jerk q, per
  // axis: F = [1 dt dt^2/2; 0 1 dt; 0 0 1] and the exact discrete noise.
  using Mat9 = kalman::Mat<9>;
  Mat9 P;
  P << s.P, held_a_.P_ax.transpose(), held_a_.P_ax, held_a_.P_aa;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  Mat9 F = Mat9::Identity();
  F.block<3, 3>(0, 3) = dt * I;
  F.block<3, 3>(0, 6) = 0.5 * dt * dt * I;
  F.block<3, 3>(3, 6) = dt * I;
  const double q = o_.held.jerk_sigma_m_s3 * o_.held.jerk_sigma_m_s3;
  const double d2 = dt * dt, d3 = d2 * dt, d4 = d3 * dt, d5 = d4 * dt;
  Eigen::Matrix3d q1;
  q1 << d5 / 20.0, d4 / 8.0, d3 / 6.0, d4 / 8.0, d3 / 3.0, d2 / 2.0, d3 / 6.0, d2 / 2.0, dt;
  Mat9 Q;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Q.block<3, 3>(3 * r, 3 * c) = q * q1(r, c) * I;
  s.x.head<3>() += dt * s.x.tail<3>() + 0.5 * d2 * held_a_.a;
  s.x.tail<3>() += dt * held_a_.a;
  P = F * P * F.transpose() + Q;
  P = 0.5 * (P + P.transpose());
  s.P = P.topLeftCorner<6, 6>();
  held_a_.P_ax = P.bottomLeftCorner<3, 6>();
  held_a_.P_aa = P.bottomRightCorner<3, 3>();
}

void BallisticFilter::mix_held_acceleration(const std::array<double, kMaxModes>& w, const Vec6& x_mixed) {
  // The IMM mixing over the augmented state [p, v, a]. A flying ball that a
  // hand takes has gravity's acceleration until the hand acts, and then
  // whatever the hand gives it: a flight model contributes gravity with the
  // hand's prior spread (initial_accel_sigma_m_s2), uncorrelated with its
  // [p, v]. (With no spread, the held model met every catch sure of
  // gravity and lost the recording's balls: estimate / raw 8.1.) The held
  // model contributes its own.
  const auto h = static_cast<std::size_t>(held_mode_);
  auto accel_of = [&](std::size_t i) -> Eigen::Vector3d { return i == h ? held_a_.a : o_.gravity_m_s2; };
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < static_cast<std::size_t>(modes_); ++i) a += w[i] * accel_of(i);
  const double s0 = o_.held.initial_accel_sigma_m_s2;
  const Eigen::Matrix3d prior_aa = Eigen::Matrix3d::Identity() * s0 * s0;
  HeldAcceleration out;
  out.a = a;
  for (std::size_t i = 0; i < static_cast<std::size_t>(modes_); ++i) {
    const Eigen::Vector3d da = accel_of(i) - a;
    const Vec6 dx = m_[i].x - x_mixed;
    out.P_aa += w[i] * da * da.transpose();
    out.P_ax += w[i] * da * dx.transpose();
    if (i == h) {
      out.P_aa += w[i] * held_a_.P_aa;
      out.P_ax += w[i] * held_a_.P_ax;
    } else {
      out.P_aa += w[i] * prior_aa;
    }
  }
  out.P_aa = 0.5 * (out.P_aa + out.P_aa.transpose());
  held_a_ = out;
}

template <int M>
void BallisticFilter::update_held_acceleration(const kalman::Mat<M, 6>& H, const kalman::Innovation<M>& in) {
  const BallisticState& s = m_[static_cast<std::size_t>(held_mode_)];
  // The joint update's acceleration rows: K_a = P_ax H^T S^-1.
  const kalman::Mat<3, M> K_a = held_a_.P_ax * H.transpose() * in.S_inv;
  const kalman::Mat<M, 6> HP = H * s.P;
  held_a_.a += K_a * in.y;
  held_a_.P_aa -= K_a * H * held_a_.P_ax.transpose();
  held_a_.P_aa = 0.5 * (held_a_.P_aa + held_a_.P_aa.transpose());
  held_a_.P_ax -= K_a * HP;
}

Eigen::Matrix<double, BallisticFilter::kMaxModes, BallisticFilter::kMaxModes> BallisticFilter::transitions(
    double dt) const {
  // The chain's generator G (rates i -> j off the diagonal, rows summing to
  // zero); the transition probabilities over dt are exp(G dt), exactly.
  Eigen::Matrix<double, kMaxModes, kMaxModes> G = Eigen::Matrix<double, kMaxModes, kMaxModes>::Zero();
  if (held_mode_ >= 0) {
    const int h = held_mode_;
    const double catch_rate = 1.0 / o_.held.mean_flight_s, throw_rate = 1.0 / o_.held.mean_held_s;
    for (int j = 0; j < modes_; ++j)
      if (kind_[static_cast<std::size_t>(j)] == Kind::kFlight) G(j, h) = catch_rate;
    G(h, 0) = throw_rate;  // a hand's throw is not yet a quiet flight
  }
  if (quiet_mode_ >= 0) {
    G(0, quiet_mode_) = 1.0 / o_.quiet.mean_disturbed_s;
    G(quiet_mode_, 0) = 1.0 / o_.quiet.mean_quiet_s;
  }
  // Rows of a generator sum to zero: the diagonal is minus the rates out.
  for (int i = 0; i < kMaxModes; ++i) G(i, i) = -G.row(i).sum();
  return (G * dt).exp();
}

void BallisticFilter::mix(double dt) {
  const Eigen::Matrix<double, kMaxModes, kMaxModes> Pi = transitions(dt);
  std::array<double, kMaxModes> c{};
  for (int j = 0; j < modes_; ++j)
    for (int i = 0; i < modes_; ++i) c[static_cast<std::size_t>(j)] += Pi(i, j) * mu_[static_cast<std::size_t>(i)];
  std::array<BallisticState, kMaxModes> mixed = m_;
  for (int j = 0; j < modes_; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    if (!(c[uj] > 0.0)) continue;
    Vec6 x = Vec6::Zero();
    std::array<double, kMaxModes> w{};
    for (int i = 0; i < modes_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      w[ui] = Pi(i, j) * mu_[ui] / c[uj];
      x += w[ui] * m_[ui].x;
    }
    Mat6 P = Mat6::Zero();
    for (int i = 0; i < modes_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      const Vec6 d = m_[ui].x - x;
      P += w[ui] * (m_[ui].P + d * d.transpose());
    }
    mixed[uj].x = x;
    mixed[uj].P = P;
    if (j == held_mode_ && held_accelerates()) mix_held_acceleration(w, x);
  }
  m_ = mixed;
  mu_ = c;
}

BallisticState BallisticFilter::mixture(const std::array<bool, kMaxModes>& included) const {
  // The moment-matched mixture of the included models, their
  // probabilities renormalised over them.
  double total = 0.0;
  for (int j = 0; j < modes_; ++j)
    if (included[static_cast<std::size_t>(j)]) total += mu_[static_cast<std::size_t>(j)];
  BallisticState out;
  out.t_s = m_[0].t_s;
  out.x.setZero();
  out.P.setZero();
  if (!(total > 0.0)) return out;
  for (int j = 0; j < modes_; ++j)
    if (included[static_cast<std::size_t>(j)])
      out.x += mu_[static_cast<std::size_t>(j)] / total * m_[static_cast<std::size_t>(j)].x;
  for (int j = 0; j < modes_; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    if (!included[uj]) continue;
    const Vec6 d = m_[uj].x - out.x;
    out.P += mu_[uj] / total * (m_[uj].P + d * d.transpose());
  }
  out.P = 0.5 * (out.P + out.P.transpose());
  return out;
}

void BallisticFilter::combine() {
  std::array<bool, kMaxModes> all{};
  for (int j = 0; j < modes_; ++j) all[static_cast<std::size_t>(j)] = true;
  s_ = mixture(all);
}

BallisticState BallisticFilter::window_state() const {
  if (!imm()) return s_;
  std::array<bool, kMaxModes> gating{};
  bool all_gate = true, any_gates = false;
  for (int j = 0; j < modes_; ++j) {
    gating[static_cast<std::size_t>(j)] = gates(j);
    all_gate = all_gate && gates(j);
    any_gates = any_gates || (gates(j) && mu_[static_cast<std::size_t>(j)] > 0.0);
  }
  return all_gate || !any_gates ? s_ : mixture(gating);
}

void BallisticFilter::weigh(const std::array<double, kMaxModes>& log_likelihood) {
  double top = -1e300;
  for (int j = 0; j < modes_; ++j) top = std::max(top, log_likelihood[static_cast<std::size_t>(j)]);
  std::array<double, kMaxModes> w{};
  double sum = 0.0;
  for (int j = 0; j < modes_; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    w[uj] = mu_[uj] * std::exp(log_likelihood[uj] - top);
    sum += w[uj];
  }
  if (!(sum > 0.0)) return;  // none explains it: keep the prior
  const double floor = min_probability();
  double norm = 0.0;
  for (int j = 0; j < modes_; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    w[uj] = std::max(w[uj] / sum, floor);
    norm += w[uj];
  }
  for (int j = 0; j < modes_; ++j) mu_[static_cast<std::size_t>(j)] = w[static_cast<std::size_t>(j)] / norm;
}

bool BallisticFilter::gates(int j) const {
  // The gate is the union of the models' validation regions. The flight
  // models always take part; the held model, whose region is wide, only
  // when probable enough (HeldModelOptions::gate_min_probability). (The
  // two-model filter before the quiet mode also left the flight model out
  // while the hand had all but ruled it out; with the quiet mode that cost
  // the crossing render 0.535 -> 0.577 of raw: a ball leaving a hand, or
  // crossing another, fell outside every gate.)
  if (j != held_mode_) return true;
  return mu_[static_cast<std::size_t>(j)] >= o_.held.gate_min_probability;
}

void BallisticFilter::propagate_mode(int j, double dt) {
  const auto uj = static_cast<std::size_t>(j);
  if (kind_[uj] != Kind::kHeld) propagate(o_, accel_sigma_[uj], m_[uj], dt);
  else if (held_accelerates()) propagate_held_accelerating(dt);
  else propagate_held(o_.held, m_[uj], dt);
}

void BallisticFilter::propagate(const BallisticFilterOptions& o, double accel_sigma_m_s2, BallisticState& s,
                                double dt) {
  if (dt <= 0.0) return;
  const double q = accel_sigma_m_s2 * accel_sigma_m_s2;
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
  const double dt = t_s - s_.t_s;
  if (!imm()) {
    propagate(o_, o_.accel_sigma_m_s2, s_, dt);
    s_.t_s = t_s;
    return;
  }
  mix(dt);
  for (int j = 0; j < modes_; ++j) {
    propagate_mode(j, dt);
    m_[static_cast<std::size_t>(j)].t_s = t_s;
  }
  combine();
}

void BallisticFilter::predict_in_flight(double t_s) {
  if (!imm()) return predict(t_s);
  if (!(t_s > s_.t_s)) return;
  const double dt = t_s - s_.t_s;
  // No hand out there: the flight models propagate (without switching), the
  // held model carries the ordinary flight's prediction.
  for (int j = 0; j < modes_; ++j) {
    if (j == held_mode_) continue;
    propagate_mode(j, dt);
    m_[static_cast<std::size_t>(j)].t_s = t_s;
  }
  if (held_mode_ >= 0) m_[static_cast<std::size_t>(held_mode_)] = m_[0];
  if (held_accelerates()) {
    // Out there the only acceleration is gravity's.
    held_a_.a = o_.gravity_m_s2;
    held_a_.P_aa.setZero();
    held_a_.P_ax.setZero();
  }
  combine();
}

BallisticState BallisticFilter::peek(double t_s) const {
  if (imm()) {
    BallisticFilter f = *this;
    f.predict(t_s);
    return f.s_;
  }
  BallisticState s = s_;
  if (t_s > s.t_s) {
    propagate(o_, o_.accel_sigma_m_s2, s, t_s - s.t_s);
    s.t_s = t_s;
  }
  return s;
}

namespace {

std::optional<kalman::Innovation<2>> pixel_innovation_of(const BallisticState& s, const PinholeCamera& camera,
                                                         const Eigen::Vector2d& pixel,
                                                         const Eigen::Matrix2d& R_px2, const ExposureModel& e,
                                                         kalman::Mat<2, 6>* H_out = nullptr) {
  const Eigen::Vector3d seen = s.position() + e.velocity_gain_s * s.velocity() + e.offset_m;
  const auto predicted = camera.project(seen);
  if (!predicted) return std::nullopt;
  kalman::Mat<2, 6> H = kalman::Mat<2, 6>::Zero();
  const Eigen::Matrix<double, 2, 3> J = camera.projection_jacobian(seen);
  H.leftCols<3>() = J;
  H.rightCols<3>() = e.velocity_gain_s * J;
  if (H_out) *H_out = H;
  const Eigen::Matrix2d R = R_px2 + (e.sigma_m * e.sigma_m) * J * J.transpose();
  return kalman::innovation<6, 2>(pixel - *predicted, s.P, H, R);
}

kalman::Mat<3, 6> position_H() {
  kalman::Mat<3, 6> H = kalman::Mat<3, 6>::Zero();
  H.leftCols<3>().setIdentity();
  return H;
}

}  // namespace

std::optional<kalman::Innovation<2>> BallisticFilter::pixel_innovation(const PinholeCamera& camera,
                                                                      const Eigen::Vector2d& pixel,
                                                                      const Eigen::Matrix2d& R_px2,
                                                                      const ExposureModel& exposure) const {
  if (!imm()) return pixel_innovation_of(s_, camera, pixel, R_px2, exposure);
  std::optional<kalman::Innovation<2>> best;
  for (int j = 0; j < modes_; ++j) {
    if (!gates(j)) continue;
    const auto in = pixel_innovation_of(m_[static_cast<std::size_t>(j)], camera, pixel, R_px2, exposure);
    if (in && (!best || in->nis < best->nis)) best = in;
  }
  return best;
}

namespace {

Eigen::Vector3d seen_position(const BallisticState& s, const ExposureModel& e) {
  return s.position() + e.velocity_gain_s * s.velocity() + e.offset_m;
}

}  // namespace

void BallisticFilter::apply_pixel_update(const PinholeCamera& camera, const Eigen::Matrix2d& R_px2,
                                         const kalman::Innovation<2>& in, const ExposureModel& exposure) {
  if (!imm()) {
    kalman::Mat<2, 6> H = kalman::Mat<2, 6>::Zero();
    const Eigen::Matrix<double, 2, 3> J = camera.projection_jacobian(seen_position(s_, exposure));
    H.leftCols<3>() = J;
    H.rightCols<3>() = exposure.velocity_gain_s * J;
    kalman::apply_update<6, 2>(s_.x, s_.P, H, in);
    return;
  }
  // `in` is one model's innovation (pixel_innovation's choice): recover the
  // centroid from the model it fits.
  std::optional<Eigen::Vector2d> pixel;
  double best = 1e300;
  for (int j = 0; j < modes_; ++j) {
    const BallisticState& m = m_[static_cast<std::size_t>(j)];
    const auto p = camera.project(seen_position(m, exposure));
    if (!p) continue;
    const auto again = pixel_innovation_of(m, camera, in.y + *p, R_px2, exposure);
    if (again && std::abs(again->nis - in.nis) < best) best = std::abs(again->nis - in.nis), pixel = in.y + *p;
  }
  if (pixel) apply_pixel_update(camera, *pixel, R_px2, in, exposure);
}

void BallisticFilter::apply_pixel_update(const PinholeCamera& camera, const Eigen::Vector2d& pixel,
                                         const Eigen::Matrix2d& R_px2, const kalman::Innovation<2>& in,
                                         const ExposureModel& exposure) {
  if (!imm()) return apply_pixel_update(camera, R_px2, in, exposure);
  std::array<double, kMaxModes> ll;
  ll.fill(kImpossibleLogLikelihood);
  for (std::size_t j = 0; j < static_cast<std::size_t>(modes_); ++j) {
    kalman::Mat<2, 6> H;
    const auto in_j = pixel_innovation_of(m_[j], camera, pixel, R_px2, exposure, &H);
    if (!in_j) continue;
    ll[j] = log_gaussian(in_j->nis, in_j->S.determinant(), 2);
    if (static_cast<int>(j) == held_mode_ && held_accelerates()) update_held_acceleration<2>(H, *in_j);
    kalman::apply_update<6, 2>(m_[j].x, m_[j].P, H, *in_j);
  }
  weigh(ll);
  combine();
}

kalman::Innovation<3> BallisticFilter::position_innovation(const Eigen::Vector3d& z_m,
                                                           const Eigen::Matrix3d& R_m2) const {
  const kalman::Mat<3, 6> H = position_H();
  if (!imm()) return kalman::innovation<6, 3>(z_m - s_.position(), s_.P, H, R_m2);
  std::optional<kalman::Innovation<3>> best;
  for (int j = 0; j < modes_; ++j) {
    if (!gates(j)) continue;
    const BallisticState& m = m_[static_cast<std::size_t>(j)];
    const auto in = kalman::innovation<6, 3>(z_m - m.position(), m.P, H, R_m2);
    if (!best || in.nis < best->nis) best = in;
  }
  return *best;  // some model always gates (gates())
}

void BallisticFilter::apply_position_update(const Eigen::Matrix3d& R_m2,
                                            const kalman::Innovation<3>& in) {
  const kalman::Mat<3, 6> H = position_H();
  if (!imm()) {
    kalman::apply_update<6, 3>(s_.x, s_.P, H, in);
    return;
  }
  // As for pixels: recover the point from the model `in` belongs to.
  int from = 0;
  double closest = 1e300;
  for (int j = 0; j < modes_; ++j) {
    const auto again = kalman::innovation<6, 3>(in.y, m_[static_cast<std::size_t>(j)].P, H, R_m2);
    if (std::abs(again.nis - in.nis) < closest) closest = std::abs(again.nis - in.nis), from = j;
  }
  apply_position_update(Eigen::Vector3d(in.y + m_[static_cast<std::size_t>(from)].position()), R_m2, in);
}

void BallisticFilter::apply_position_update(const Eigen::Vector3d& z_m, const Eigen::Matrix3d& R_m2,
                                            const kalman::Innovation<3>& in) {
  if (!imm()) return apply_position_update(R_m2, in);
  const kalman::Mat<3, 6> H = position_H();
  std::array<double, kMaxModes> ll{};
  for (std::size_t j = 0; j < static_cast<std::size_t>(modes_); ++j) {
    const auto in_j = kalman::innovation<6, 3>(z_m - m_[j].position(), m_[j].P, H, R_m2);
    ll[j] = log_gaussian(in_j.nis, in_j.S.determinant(), 3);
    if (static_cast<int>(j) == held_mode_ && held_accelerates()) update_held_acceleration<3>(H, in_j);
    kalman::apply_update<6, 3>(m_[j].x, m_[j].P, H, in_j);
  }
  weigh(ll);
  combine();
}

void BallisticFilter::apply_impact(const std::optional<StrikingBody>& body) {
  apply_impact(body, o_.impact_law());
}

void BallisticFilter::apply_impact(const std::optional<StrikingBody>& body, const ImpactLaw& law) {
  if (!imm()) {
    impact(o_, law, s_, body);
    return;
  }
  for (int j = 0; j < modes_; ++j) {
    const std::optional<Eigen::Matrix3d> A = impact(o_, law, m_[static_cast<std::size_t>(j)], body);
    if (j != held_mode_ || !held_accelerates()) continue;
    // The hand's acceleration keeps its link to the velocity through the
    // same linear map; a velocity unknown again has none.
    if (A) held_a_.P_ax.rightCols<3>() = held_a_.P_ax.rightCols<3>() * A->transpose();
    else held_a_.P_ax.rightCols<3>().setZero();
  }
  // A bat sends the ball flying: after a reported hit it is in flight.
  if (body && held_mode_ >= 0) {
    const double floor = o_.held.min_probability;
    const double moved = mu_[static_cast<std::size_t>(held_mode_)] - floor;
    mu_[static_cast<std::size_t>(held_mode_)] = floor;
    mu_[0] += moved;
  }
  combine();
}

void BallisticFilter::widen_velocity(double sigma_m_s) {
  const Eigen::Matrix3d Q = Eigen::Matrix3d::Identity() * sigma_m_s * sigma_m_s;
  if (!imm()) {
    s_.P.bottomRightCorner<3, 3>() += Q;
    return;
  }
  for (int j = 0; j < modes_; ++j) m_[static_cast<std::size_t>(j)].P.bottomRightCorner<3, 3>() += Q;
  combine();
}

std::optional<Eigen::Matrix3d> BallisticFilter::impact(const BallisticFilterOptions& o, const ImpactLaw& law,
                                                       BallisticState& s, const std::optional<StrikingBody>& body) {
  if (!body) {
    // Nothing known about the hit: the velocity after it is (nearly)
    // independent of the one before, the cross-covariance with the
    // position is dropped with it.
    const double sigma = o.unknown_impact_velocity_sigma_m_s;
    s.P.topRightCorner<3, 3>().setZero();
    s.P.bottomLeftCorner<3, 3>().setZero();
    s.P.bottomRightCorner<3, 3>() = Eigen::Matrix3d::Identity() * sigma * sigma;
    return std::nullopt;
  }
  // Restitution along the body's motion (a bat moves along its face's
  // normal): the relative normal velocity reverses and loses (1 - e); the
  // tangential part is kept. v <- v_body + A (v - v_body), A = I - (1 + e) n n^T.
  const Eigen::Vector3d v_body = body->velocity_m_s;
  const double body_speed = v_body.norm();
  const Eigen::Vector3d n = body_speed > 1e-6 ? Eigen::Vector3d(v_body / body_speed) : Eigen::Vector3d(0.0, 0.0, 1.0);
  const Eigen::Vector3d v_rel = s.velocity() - v_body;
  const double v_n = v_rel.dot(n);
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  if (v_n < 0.0) {  // approaching: otherwise there is nothing to reverse
    A -= (1.0 + law.restitution) * n * n.transpose();
    s.x.tail<3>() = v_body + A * v_rel;
  }
  Mat6 Phi = Mat6::Identity();
  Phi.bottomRightCorner<3, 3>() = A;
  s.P = Phi * s.P * Phi.transpose();
  const double se = law.restitution_sigma * std::min(v_n, 0.0);  // dv/de = -v_n n
  s.P.bottomRightCorner<3, 3>() += se * se * n * n.transpose() +
                                   Eigen::Matrix3d::Identity() * law.residual_sigma_m_s * law.residual_sigma_m_s;
  s.P = 0.5 * (s.P + s.P.transpose());
  return A;
}

}  // namespace vigil
