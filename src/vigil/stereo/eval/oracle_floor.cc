#include "vigil/stereo/eval/oracle_floor.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace vigil {
namespace {

constexpr double kForever = std::numeric_limits<double>::infinity();

struct Segment {
  double start_s, end_s;
  bool hand;
};

// What a parameter does to the position: a constant acceleration or a
// linearly growing one (the cubic's a and j) over [start, end], or a
// velocity step at start (an impact).
enum class Basis { kAcceleration, kJerk, kVelocityStep };

struct Column {
  Basis basis;
  double start_s, end_s;
};

// The position at t caused by a unit acceleration (u - start)^n on
// [start, end] and nothing elsewhere, starting from rest: the integral of
// (t - u) acc(u) du. Zero up to start; after end a straight line, the
// velocity and position the segment left (which is what makes every join
// C1). T is the time since start, M the part of the segment up to t.
double integrated(int power_n, double start_s, double end_s, double t_s) {
  const double T = t_s - start_s;
  if (T <= 0.0) return 0.0;
  const double M = std::min(t_s, end_s) - start_s;
  return power_n == 0 ? T * M - 0.5 * M * M : 0.5 * T * M * M - M * M * M / 3.0;
}

double column_value(const Column& c, double t_s) {
  switch (c.basis) {
    case Basis::kAcceleration: return integrated(0, c.start_s, c.end_s, t_s);
    case Basis::kJerk: return integrated(1, c.start_s, c.end_s, t_s);
    case Basis::kVelocityStep: return std::max(0.0, t_s - c.start_s);
  }
  return 0.0;
}

bool ends_hold(PhaseEventKind k) { return k == PhaseEventKind::kThrow; }

// The phases from the first point on, and the impacts in flight.
struct Timeline {
  std::vector<Segment> segments;
  std::vector<double> impacts_s;
  int inconsistent = 0;
};

Timeline timeline(std::vector<PhaseEvent> events, double t0_s) {
  std::stable_sort(events.begin(), events.end(),
                   [](const PhaseEvent& a, const PhaseEvent& b) { return a.t_s < b.t_s; });
  // The phase at the first point: what the last event before it left, or
  // else what the next one ends. An impact leaves and ends a flight.
  bool hand = false;
  const auto next = std::find_if(events.begin(), events.end(), [&](const PhaseEvent& e) { return e.t_s > t0_s; });
  if (next != events.begin())
    hand = std::prev(next)->kind == PhaseEventKind::kCatch;
  else if (next != events.end())
    hand = ends_hold(next->kind);
  Timeline tl;
  double start = t0_s;
  for (auto e = next; e != events.end(); ++e) {
    const bool consistent = e->kind == PhaseEventKind::kCatch ? !hand : hand == ends_hold(e->kind);
    if (!consistent) ++tl.inconsistent;
    if (e->kind == PhaseEventKind::kImpact) {
      if (!hand) tl.impacts_s.push_back(e->t_s);
      continue;
    }
    // A throw in flight changes nothing; a catch in a hand begins a new
    // hold (the throw between was missed: a new cubic at least lets the
    // motion change there).
    if (e->kind == PhaseEventKind::kThrow && !hand) continue;
    tl.segments.push_back({start, e->t_s, hand});
    start = e->t_s;
    hand = e->kind == PhaseEventKind::kCatch;
  }
  tl.segments.push_back({start, kForever, hand});
  return tl;
}

// The parameters after p0 and v0, in the order they begin. A hold is one
// cubic, or C1-joined cubics on knots every knot_s from the catch: knots
// placed from the past only (a knot placed from the coming throw's time
// would let the future decide the model).
std::vector<Column> columns(const Timeline& tl, double knot_s, double last_t_s) {
  std::vector<Column> out;
  for (const Segment& s : tl.segments) {
    if (!s.hand) continue;
    const double end = std::min(s.end_s, last_t_s);
    double k = s.start_s;
    do {
      const double k_end = knot_s > 0.0 ? std::min(k + knot_s, s.end_s) : s.end_s;
      out.push_back({Basis::kAcceleration, k, k_end});
      out.push_back({Basis::kJerk, k, k_end});
      k = k_end;
    } while (k < end);
  }
  for (double t : tl.impacts_s) out.push_back({Basis::kVelocityStep, t, kForever});
  std::stable_sort(out.begin(), out.end(), [](const Column& a, const Column& b) { return a.start_s < b.start_s; });
  return out;
}

// Gravity's known part of z at t: -g over the flights up to t.
double gravity_offset_m(const Timeline& tl, double g, double t_s) {
  double z = 0.0;
  for (const Segment& s : tl.segments)
    if (!s.hand) z -= g * integrated(0, s.start_s, s.end_s, t_s);
  return z;
}

bool in_hand_at(const Timeline& tl, double t_s) {
  for (const Segment& s : tl.segments)
    if (t_s <= s.end_s) return s.hand;
  return false;
}

// Least squares one row at a time: R (upper triangular) and Q^T y of the
// rows so far; a new column is zero in every earlier row, so it enters as a
// zero column of R.
class IncrementalLeastSquares {
 public:
  void add_column() {
    const Eigen::Index m = R_.rows();
    R_.conservativeResize(m + 1, m + 1);
    R_.row(m).setZero();
    R_.col(m).setZero();
    qty_.conservativeResize(m + 1, 3);
    qty_.row(m).setZero();
    column_norm2_.conservativeResize(m + 1);
    column_norm2_(m) = 0.0;
  }

  void add_row(Eigen::VectorXd a, Eigen::RowVector3d y) {
    column_norm2_ += a.cwiseAbs2();
    const Eigen::Index m = R_.rows();
    for (Eigen::Index i = 0; i < m; ++i) {
      if (a(i) == 0.0) continue;
      const double r = std::hypot(R_(i, i), a(i));
      const double c = R_(i, i) / r, s = a(i) / r;
      for (Eigen::Index j = i; j < m; ++j) {
        const double rij = R_(i, j);
        R_(i, j) = c * rij + s * a(j);
        a(j) = c * a(j) - s * rij;
      }
      const Eigen::RowVector3d q = qty_.row(i);
      qty_.row(i) = c * q + s * y;
      y = c * y - s * q;
    }
  }

  bool determined(double tolerance) const {
    for (Eigen::Index i = 0; i < R_.rows(); ++i)
      if (!(std::abs(R_(i, i)) > tolerance * std::sqrt(column_norm2_(i)))) return false;
    return true;
  }

  // The fitted value at a row, and its leverage (the fitted value's
  // variance over a raw point's, for white raw errors). The projection of
  // the data on the columns' span is unique whether or not every parameter
  // is: with R rank deficient its pseudo-inverse gives it (the minimum-norm
  // solution; a parameter no row has seen yet takes nothing and the point's
  // own row is fitted exactly, so the fit is the raw point then).
  Eigen::RowVector3d fitted(const Eigen::VectorXd& a, bool full_rank, double tolerance, double* leverage) const {
    Eigen::VectorXd w;  // fitted value = w^T qty
    if (full_rank) {
      w = R_.triangularView<Eigen::Upper>().transpose().solve(a);
    } else {
      // Columns scaled to unit norm, so that the rank is decided as in
      // determined(), whatever a column's units.
      const Eigen::VectorXd scale = column_norm2_.cwiseSqrt().unaryExpr([](double n) { return n > 0 ? 1.0 / n : 1.0; });
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
      cod.setThreshold(tolerance);
      cod.compute(R_ * scale.asDiagonal());
      w = cod.pseudoInverse().transpose() * scale.cwiseProduct(a);
    }
    *leverage = w.squaredNorm();
    return w.transpose() * qty_;
  }

  int parameters() const { return static_cast<int>(R_.rows()); }

 private:
  Eigen::MatrixXd R_, qty_;
  Eigen::VectorXd column_norm2_;
};

}  // namespace

OracleFloorSeries oracle_floor(const std::vector<PhaseEvent>& events, const std::vector<double>& t_s,
                               const std::vector<Eigen::Vector3d>& raw_m, const OracleFloorOptions& o) {
  if (t_s.size() != raw_m.size()) throw std::invalid_argument("oracle_floor: times and points differ in number");
  for (std::size_t k = 0; k < t_s.size(); ++k)
    if (!std::isfinite(t_s[k]) || (k > 0 && t_s[k] < t_s[k - 1]))
      throw std::invalid_argument("oracle_floor: the times must be finite and ascending");
  if (o.hand_knot_interval_s > 0.0 && o.hand_knot_interval_s < 1e-3)
    throw std::invalid_argument("oracle_floor: hand knots under a millisecond apart (more parameters than fields)");
  OracleFloorSeries out;
  if (t_s.empty()) return out;
  const double t0 = t_s.front();
  const Timeline tl = timeline(events, t0);
  out.inconsistent_events = tl.inconsistent;
  const std::vector<Column> cols = columns(tl, o.hand_knot_interval_s, t_s.back());

  IncrementalLeastSquares ls;
  ls.add_column();  // p0
  ls.add_column();  // v0
  std::size_t begun = 0;
  for (std::size_t k = 0; k < t_s.size(); ++k) {
    const double t = t_s[k];
    while (begun < cols.size() && cols[begun].start_s < t) {
      ls.add_column();
      ++begun;
    }
    Eigen::VectorXd a(2 + static_cast<Eigen::Index>(begun));
    a(0) = 1.0;
    a(1) = t - t0;
    for (std::size_t c = 0; c < begun; ++c) a(2 + static_cast<Eigen::Index>(c)) = column_value(cols[c], t);
    const Eigen::Vector3d known(0.0, 0.0, gravity_offset_m(tl, o.gravity_m_s2, t));
    ls.add_row(a, (raw_m[k] - known).transpose());

    OracleFloorPoint p;
    p.in_hand = in_hand_at(tl, t);
    p.determined = ls.determined(o.rank_tolerance);
    p.p_m = ls.fitted(a, p.determined, o.rank_tolerance, &p.variance_factor).transpose() + known;
    out.points.push_back(p);
  }
  out.parameters = ls.parameters();
  return out;
}

}  // namespace vigil
