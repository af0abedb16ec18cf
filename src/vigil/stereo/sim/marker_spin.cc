#include "vigil/stereo/sim/marker_spin.h"

#include "vigil/core/golden_section.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vigil::sim {
namespace {

// The least-squares fit for one spin rate (0: the plain gravity parabola).
struct Solved {
  Eigen::Matrix<double, 4, 3> coef;  // rows c0, c1, A, B; columns x, y, z
  double rms_m;
};

Solved solve(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, int i0, int i1, double t_ref,
             double g, double w) {
  const int n = i1 - i0 + 1;
  const int cols = w > 0.0 ? 4 : 2;
  Eigen::MatrixXd design(n, cols);
  Eigen::MatrixXd y(n, 3);
  for (int r = 0; r < n; ++r) {
    const double tau = t[i0 + r] - t_ref;
    design(r, 0) = 1.0;
    design(r, 1) = tau;
    if (cols == 4) {
      design(r, 2) = std::cos(w * tau);
      design(r, 3) = std::sin(w * tau);
    }
    y.row(r) = p[i0 + r].transpose();
    y(r, 2) += 0.5 * g * tau * tau;  // gravity is known: only the rest is fitted
  }
  const Eigen::MatrixXd c = design.colPivHouseholderQr().solve(y);
  Solved s;
  s.coef.setZero();
  s.coef.topRows(cols) = c;
  s.rms_m = std::sqrt((design * c - y).rowwise().squaredNorm().sum() / n);
  return s;
}

// The largest |A cos + B sin|: the ellipse's semi-major axis.
double circle_radius(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Matrix2d gram;
  gram << a.dot(a), a.dot(b), a.dot(b), b.dot(b);
  return std::sqrt(std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(gram).eigenvalues()(1)));
}

}  // namespace

Eigen::Vector3d MarkerSpinFit::centre(double t_s) const {
  const double tau = t_s - t_ref_s;
  Eigen::Vector3d c = c0_W + c1_W * tau;
  c.z() -= 0.5 * gravity_m_s2 * tau * tau;
  return c;
}

Eigen::Vector3d MarkerSpinFit::velocity(double t_s) const {
  Eigen::Vector3d v = c1_W;
  v.z() -= gravity_m_s2 * (t_s - t_ref_s);
  return v;
}

Eigen::Vector3d MarkerSpinFit::marker_offset(double t_s) const {
  if (!spinning) return Eigen::Vector3d::Zero();
  const double wt = spin_rad_s * (t_s - t_ref_s);
  return a_W * std::cos(wt) + b_W * std::sin(wt);
}

MarkerSpinFit fit_marker_spin(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, int i0, int i1,
                              double g, const MarkerSpinOptions& o) {
  if (!(o.min_turn_rad > 0.0 && o.max_spin_rad_s > 0.0 && o.spin_step_rad_s > 0.0 && o.max_radius_m > 0.0 &&
        o.min_gain >= 1.0 && g > 0.0))
    throw std::invalid_argument("fit_marker_spin: rates, step, radius and gravity must be positive, the gain at least 1");
  if (i0 < 0 || i1 >= static_cast<int>(t.size()) || i1 >= static_cast<int>(p.size()) || i1 - i0 + 1 < 6)
    throw std::invalid_argument("fit_marker_spin: needs at least 6 samples inside the arrays");
  for (int i = i0; i < i1; ++i)
    if (!(t[i + 1] > t[i])) throw std::invalid_argument("fit_marker_spin: times must ascend");

  MarkerSpinFit f;
  f.gravity_m_s2 = g;
  f.t_ref_s = 0.5 * (t[i0] + t[i1]);
  const Solved plain = solve(t, p, i0, i1, f.t_ref_s, g, 0.0);
  f.c0_W = plain.coef.row(0).transpose();
  f.c1_W = plain.coef.row(1).transpose();
  f.parabola_rms_m = f.rms_m = plain.rms_m;

  const double w_min = o.min_turn_rad / (t[i1] - t[i0]);
  if (w_min > o.max_spin_rad_s) return f;  // too short a flight to show a turn
  // Grid, then golden section on the best grid cell. The residual is
  // smooth in w but has a local minimum near each alias, hence the grid.
  auto rms_at = [&](double w) { return solve(t, p, i0, i1, f.t_ref_s, g, w).rms_m; };
  double best_w = w_min, best_rms = rms_at(w_min);
  for (double w = w_min + o.spin_step_rad_s; w <= o.max_spin_rad_s; w += o.spin_step_rad_s) {
    const double r = rms_at(w);
    if (r < best_rms) {
      best_rms = r;
      best_w = w;
    }
  }
  const double w = golden_section_minimum(rms_at, std::max(w_min, best_w - o.spin_step_rad_s),
                                         std::min(o.max_spin_rad_s, best_w + o.spin_step_rad_s), 40);
  const Solved spin = solve(t, p, i0, i1, f.t_ref_s, g, w);
  const Eigen::Vector3d a = spin.coef.row(2).transpose(), b = spin.coef.row(3).transpose();
  const double radius = circle_radius(a, b);
  if (radius > o.max_radius_m || spin.rms_m * o.min_gain > plain.rms_m) return f;
  f.spinning = true;
  f.spin_rad_s = w;
  f.c0_W = spin.coef.row(0).transpose();
  f.c1_W = spin.coef.row(1).transpose();
  f.a_W = a;
  f.b_W = b;
  f.rms_m = spin.rms_m;
  f.radius_m = radius;
  return f;
}

}  // namespace vigil::sim
