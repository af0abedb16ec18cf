// The Kalman filter arithmetic, in one place, for fixed-size states. Every
// filter in vigil (ball, robot, stereo ball) calls these functions (the
// update in two steps, innovation() then apply_update(), and their forms
// for a measurement of the state's head); the models (F, Q, H, R) are
// theirs, the algebra is here.
//
//   predict:  P <- F P F^T + Q   (constant-velocity F; the mean is the model's job)
//   update:   y = z - h(x)         innovation
//             S = H P H^T + R      innovation covariance
//             K = P H^T S^-1       gain
//             x <- x + K y
//             P <- P - K S K^T = P - K (H P)   (the optimal gain's form,
//                                     symmetrised; a tenth of the flops of
//                                     the Joseph form, which only matters
//                                     for suboptimal gains or floats)
// The normalised innovation squared y^T S^-1 y is returned so that callers
// can gate with a chi-squared test before committing an update.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/Core>

#include <algorithm>

namespace vigil::kalman {

template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
template <int R, int C = R>
using Mat = Eigen::Matrix<double, R, C>;

/// Covariance prediction P <- F P F^T + Q for a constant-velocity model with
/// state [p (K), v (K)] and F = [I dt*I; 0 I], in block form (a quarter of
/// the flops of the dense product):
///   P_pp <- P_pp + dt (P_pv + P_vp) + dt^2 P_vv,  P_pv <- P_pv + dt P_vv.
template <int K>
inline void predict_covariance_cv(Mat<2 * K>& P, double dt, const Mat<2 * K>& Q) {
  const Mat<K> Pvv = P.template bottomRightCorner<K, K>();
  const Mat<K> Ppv = P.template topRightCorner<K, K>() + dt * Pvv;
  P.template topLeftCorner<K, K>() +=
      dt * (P.template topRightCorner<K, K>() + P.template bottomLeftCorner<K, K>()) + dt * dt * Pvv;
  P.template topRightCorner<K, K>() = Ppv;
  P.template bottomLeftCorner<K, K>() = Ppv.transpose();
  P += Q;
  P = 0.5 * (P + P.transpose());
}

template <int M>
struct Innovation {
  Vec<M> y;
  Mat<M> S;
  Mat<M> S_inv;  // small and fixed-size: Eigen inverts it in closed form
  double nis = 0.0;  // y^T S^-1 y, chi-squared with M degrees of freedom
};

/// Innovation of measurement z against state (x, P); does not change them.
template <int N, int M>
inline Innovation<M> innovation(const Vec<M>& y, const Mat<N>& P, const Mat<M, N>& H,
                                const Mat<M>& R) {
  Innovation<M> in;
  in.y = y;
  in.S = H * P * H.transpose() + R;
  in.S_inv = in.S.inverse();
  in.nis = y.dot(in.S_inv * y);
  return in;
}

/// Applies an update whose innovation was computed by innovation().
/// R is not needed here: it is in S already.
template <int N, int M>
inline void apply_update(Vec<N>& x, Mat<N>& P, const Mat<M, N>& H, const Innovation<M>& in) {
  const Mat<M, N> HP = H * P;
  const Mat<N, M> K = HP.transpose() * in.S_inv;  // P H^T S^-1 (P symmetric)
  x += K * in.y;
  P.noalias() -= K * HP;
  P = 0.5 * (P + P.transpose());
}

/// A manoeuvre re-update: applies the innovation `in` (computed against P)
/// against P + Q_extra instead, for an innovation too large to be noise.
/// The measurement noise R is recovered from S = H P H^T + R.
template <int N, int M>
inline void apply_update_widened(Vec<N>& x, Mat<N>& P, const Mat<M, N>& H, const Innovation<M>& in,
                                 const Mat<N>& Q_extra) {
  const Mat<M> R = in.S - H * P * H.transpose();
  P += Q_extra;
  apply_update<N, M>(x, P, H, innovation<N, M>(in.y, P, H, R));
}

/// The same two steps for a measurement of the state's first M components,
/// H = [I 0] (a position out of [position, velocity]): H P H^T is P's
/// top-left block and H P its top rows, so the products with H's zeros and
/// ones are skipped. The results are the same numbers (adding zeros and
/// multiplying by one are exact); the robot and ball filters' updates run
/// on every camera packet, and these products were a tenth of its work.
template <int N, int M>
inline Innovation<M> innovation_of_head(const Vec<M>& y, const Mat<N>& P, const Mat<M>& R) {
  Innovation<M> in;
  in.y = y;
  in.S = P.template topLeftCorner<M, M>() + R;
  in.S_inv = in.S.inverse();
  in.nis = y.dot(in.S_inv * y);
  return in;
}

template <int N, int M>
inline void apply_update_of_head(Vec<N>& x, Mat<N>& P, const Innovation<M>& in) {
  const Mat<M, N> HP = P.template topRows<M>();
  const Mat<N, M> K = HP.transpose() * in.S_inv;
  x += K * in.y;
  P.noalias() -= K * HP;
  P = 0.5 * (P + P.transpose());
}

template <int N, int M>
inline void apply_update_of_head_widened(Vec<N>& x, Mat<N>& P, const Innovation<M>& in, const Mat<N>& Q_extra) {
  const Mat<M> R = in.S - P.template topLeftCorner<M, M>();
  P += Q_extra;
  apply_update_of_head<N, M>(x, P, innovation_of_head<N, M>(in.y, P, R));
}

/// Continuous white-acceleration noise of spectral density q (m^2/s^3)
/// integrated over dt for one axis of a [position, velocity] pair.
inline Mat<2> white_acceleration_q(double q, double dt) {
  Mat<2> Q;
  Q << dt * dt * dt / 3.0, dt * dt / 2.0, dt * dt / 2.0, dt;
  return q * Q;
}

/// Manoeuvre detection by innovation consistency: a running average of the
/// normalised innovation squared, which a consistent filter keeps near the
/// measurement dimension. When it runs higher the model is lagging (the
/// object accelerates more than the process noise allows), and the process
/// noise is scaled up by the excess, within [1, max_scale]; it falls back as
/// soon as the innovations are consistent again.
struct NisMonitor {
  double average = 0.0;
  void add(double nis, double weight = 0.25) { average += weight * (nis - average); }
  double q_scale(int dof, double max_scale) const {
    return std::clamp(average / static_cast<double>(dof), 1.0, max_scale);
  }
};

/// White-acceleration noise for a constant-velocity state [p (K), v (K)]
/// whose K axes have spectral densities q (independent axes).
template <int K>
inline Mat<2 * K> white_acceleration_q_cv(const Vec<K>& q, double dt) {
  Mat<2 * K> Q = Mat<2 * K>::Zero();
  for (int axis = 0; axis < K; ++axis) {
    const Mat<2> q1 = white_acceleration_q(q(axis), dt);
    Q(axis, axis) = q1(0, 0);
    Q(axis, axis + K) = q1(0, 1);
    Q(axis + K, axis) = q1(1, 0);
    Q(axis + K, axis + K) = q1(1, 1);
  }
  return Q;
}

}  // namespace vigil::kalman
