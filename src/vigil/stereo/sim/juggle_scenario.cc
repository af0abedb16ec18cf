#include "vigil/stereo/sim/juggle_scenario.h"

#include "vigil/core/sim_random.h"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vigil::sim {

const char* to_string(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::kFlight: return "flight";
    case SegmentKind::kHand: return "hand";
    case SegmentKind::kLost: return "lost";
  }
  return "?";
}

const char* to_string(HandEventKind kind) { return kind == HandEventKind::kCatch ? "catch" : "throw"; }

BallState evaluate_segment(const TrajectorySegment& s, double t) {
  BallState out;
  out.present = s.kind != SegmentKind::kLost;
  out.in_flight = s.kind == SegmentKind::kFlight;
  if (!out.present || s.knots.empty()) {
    out.present = false;
    return out;
  }
  if (s.analytic) {
    const Knot& k = s.knots.front();
    const double tau = t - k.t_s;
    out.p_WB = k.p_WB + k.v_WB * tau + 0.5 * s.a_WB * tau * tau;
    out.v_WB = k.v_WB + s.a_WB * tau;
    out.a_WB = s.a_WB;
    return out;
  }
  const std::vector<Knot>& ks = s.knots;
  if (t <= ks.front().t_s || ks.size() == 1) {
    out.p_WB = ks.front().p_WB;
    out.v_WB = ks.front().v_WB;
    return out;
  }
  if (t >= ks.back().t_s) {
    out.p_WB = ks.back().p_WB;
    out.v_WB = ks.back().v_WB;
    return out;
  }
  // The knot interval holding t, then the cubic Hermite basis on it.
  const auto it = std::upper_bound(ks.begin(), ks.end(), t, [](double v, const Knot& k) { return v < k.t_s; });
  const Knot& b = *it;
  const Knot& a = *(it - 1);
  const double h = b.t_s - a.t_s;
  const double u = (t - a.t_s) / h, u2 = u * u, u3 = u2 * u;
  out.p_WB = (2 * u3 - 3 * u2 + 1) * a.p_WB + (u3 - 2 * u2 + u) * h * a.v_WB + (-2 * u3 + 3 * u2) * b.p_WB +
             (u3 - u2) * h * b.v_WB;
  out.v_WB = ((6 * u2 - 6 * u) * (a.p_WB - b.p_WB) / h) + (3 * u2 - 4 * u + 1) * a.v_WB + (3 * u2 - 2 * u) * b.v_WB;
  out.a_WB = ((12 * u - 6) * (a.p_WB - b.p_WB) / (h * h)) + ((6 * u - 4) * a.v_WB + (6 * u - 2) * b.v_WB) / h;
  return out;
}

JuggleScenario::JuggleScenario(std::string name, double duration_s, double ball_radius_m,
                               std::vector<std::vector<TrajectorySegment>> segments,
                               std::vector<PaddleImpact> impacts, std::vector<HandEvent> hand_events)
    : name_(std::move(name)),
      duration_s_(duration_s),
      ball_radius_m_(ball_radius_m),
      segments_(std::move(segments)),
      impacts_(std::move(impacts)),
      hand_events_(std::move(hand_events)) {
  if (!(duration_s_ > 0.0)) throw std::invalid_argument(fmt::format("JuggleScenario {}: duration {} s is not positive", name_, duration_s_));
  if (!(ball_radius_m_ > 0.0)) throw std::invalid_argument(fmt::format("JuggleScenario {}: ball radius {} m is not positive", name_, ball_radius_m_));
  for (std::size_t b = 0; b < segments_.size(); ++b) {
    const auto& segs = segments_[b];
    if (segs.empty()) throw std::invalid_argument(fmt::format("JuggleScenario {}: ball {} has no segments", name_, b));
    for (std::size_t i = 0; i < segs.size(); ++i) {
      const TrajectorySegment& s = segs[i];
      auto fail = [&](const std::string& why) {
        throw std::invalid_argument(fmt::format("JuggleScenario {}: ball {} segment {} ({}, {:.6f}-{:.6f} s): {}", name_, b,
                                                i, to_string(s.kind), s.t0_s, s.t1_s, why));
      };
      if (!(s.t1_s > s.t0_s)) fail("it does not last");
      if (i > 0 && std::abs(s.t0_s - segs[i - 1].t1_s) > 1e-9) fail(fmt::format("it does not start where segment {} ends", i - 1));
      if (s.kind == SegmentKind::kLost) continue;
      if (s.knots.empty()) fail("no knots");
      if (s.analytic) {
        if (std::abs(s.knots.front().t_s - s.t0_s) > 1e-9) fail("its parabola's knot is not at its start");
        continue;
      }
      if (s.knots.size() < 2) fail("a spline needs two knots");
      for (std::size_t k = 1; k < s.knots.size(); ++k)
        if (!(s.knots[k].t_s > s.knots[k - 1].t_s)) fail(fmt::format("knot {} is not after knot {}", k, k - 1));
      if (s.knots.front().t_s > s.t0_s + 1e-9 || s.knots.back().t_s < s.t1_s - 1e-9) fail("its knots do not span it");
    }
  }
  std::stable_sort(impacts_.begin(), impacts_.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
  std::stable_sort(hand_events_.begin(), hand_events_.end(), [](const auto& a, const auto& b) { return a.t_s < b.t_s; });
}

BallState JuggleScenario::state(int ball, double t) const {
  const auto& segs = segments_[ball];
  auto it = std::upper_bound(segs.begin(), segs.end(), t, [](double v, const TrajectorySegment& s) { return v < s.t0_s; });
  const std::size_t i = it == segs.begin() ? 0 : static_cast<std::size_t>(it - segs.begin()) - 1;
  return evaluate_segment(segs[i], t);
}

double view_exit_height_m(const PinholeCamera& camera, double x, double y, double z_lo, double z_hi) {
  auto inside = [&](double z) {
    const auto px = camera.project(Eigen::Vector3d(x, y, z));
    return px && px->y() >= -0.5;
  };
  if (!inside(z_lo)) return z_lo;
  if (inside(z_hi)) return z_hi;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (z_lo + z_hi);
    (inside(mid) ? z_lo : z_hi) = mid;
  }
  return 0.5 * (z_lo + z_hi);
}

namespace {

// ---------------------------------------------------------------------------
// Planning flights and hand paths.

struct World {
  Eigen::Vector3d g_W;
  double drag_per_m;
};

Eigen::Vector3d acceleration(const World& w, const Eigen::Vector3d& v) { return w.g_W - w.drag_per_m * v.norm() * v; }

// Integrates a flight with RK4 over [t0, t0 + T] in n steps; appends every
// step's state to knots when given. Returns the state at the end.
Knot integrate(const World& w, const Knot& start, double T, int n, std::vector<Knot>* knots) {
  const double h = T / n;
  Knot k = start;
  if (knots) knots->push_back(k);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p = k.p_WB, v = k.v_WB;
    const Eigen::Vector3d a1 = acceleration(w, v);
    const Eigen::Vector3d v2 = v + 0.5 * h * a1, a2 = acceleration(w, v2);
    const Eigen::Vector3d v3 = v + 0.5 * h * a2, a3 = acceleration(w, v3);
    const Eigen::Vector3d v4 = v + h * a3, a4 = acceleration(w, v4);
    k.p_WB = p + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4);
    k.v_WB = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
    k.t_s = start.t_s + (i + 1) * h;
    if (knots) knots->push_back(k);
  }
  return k;
}

struct PlannedFlight {
  TrajectorySegment segment;
  Eigen::Vector3d v_launch, v_arrival;
};

// The free flight that leaves p0 at t0 and arrives at p1 at t1. Without drag
// the launch velocity is (p1 - p0)/T - g T/2; with drag it is found by
// shooting (the correction (p1 - p(T))/T converges in a few steps for any
// drag a ball has) and the flight is kept as dense RK4 knots, 1 ms apart,
// whose Hermite interpolation is exact to far below a micrometre.
PlannedFlight plan_flight(const World& w, const Eigen::Vector3d& p0, double t0, const Eigen::Vector3d& p1, double t1) {
  const double T = t1 - t0;
  if (!(T > 0.0)) throw std::logic_error("plan_flight: the flight does not last");
  PlannedFlight f;
  f.segment.kind = SegmentKind::kFlight;
  f.segment.t0_s = t0;
  f.segment.t1_s = t1;
  Eigen::Vector3d v0 = (p1 - p0) / T - 0.5 * w.g_W * T;
  if (w.drag_per_m == 0.0) {
    f.segment.analytic = true;
    f.segment.a_WB = w.g_W;
    f.segment.knots = {Knot{t0, p0, v0}};
    f.v_launch = v0;
    f.v_arrival = v0 + w.g_W * T;
    return f;
  }
  const int n = std::max(2, static_cast<int>(std::ceil(T / 0.001)));
  for (int it = 0; it < 50; ++it) {
    const Knot end = integrate(w, Knot{t0, p0, v0}, T, n, nullptr);
    const Eigen::Vector3d miss = p1 - end.p_WB;
    v0 += miss / T;
    if (miss.norm() < 1e-10) break;
  }
  f.segment.analytic = false;
  const Knot end = integrate(w, Knot{t0, p0, v0}, T, n, &f.segment.knots);
  f.segment.knots.back().t_s = t1;  // no rounding drift at the end
  f.v_launch = v0;
  f.v_arrival = end.v_WB;
  return f;
}

// The hand carries the ball from catch to throw along the cubic that matches
// both positions and velocities: it dips under the catch and rises into the
// throw, as a juggler's hand does.
TrajectorySegment hand_path(const Knot& from, const Knot& to) {
  TrajectorySegment s;
  s.kind = SegmentKind::kHand;
  s.t0_s = from.t_s;
  s.t1_s = to.t_s;
  s.knots = {from, to};
  return s;
}

PaddleImpact make_impact(int ball, double t, const Eigen::Vector3d& p_WB, const Eigen::Vector3d& v_before,
                         const Eigen::Vector3d& v_after, double radius, double e) {
  // With n along the velocity jump, the impact model gives
  // |dv| = (1 + e) (v_WP - v_before) . n, hence the paddle's normal speed.
  const Eigen::Vector3d dv = v_after - v_before;
  PaddleImpact im;
  im.t_s = t;
  im.ball = ball;
  im.n_W = dv.normalized();
  im.restitution = e;
  im.v_WP = (v_before.dot(im.n_W) + dv.norm() / (1.0 + e)) * im.n_W;
  im.p_WB = p_WB;
  im.p_WP = p_WB - radius * im.n_W;
  im.v_WB_before = v_before;
  im.v_WB_after = v_after;
  return im;
}

// ---------------------------------------------------------------------------
// Batting: one paddle hits n balls in turn. Impact k hits ball k mod n at
// time t_k at point q_k; a ball's flight runs from one of its impacts to its
// next, n impacts later. Spacing the impacts (rather than the flights) keeps
// the paddle's hits apart for ever, however the flights jitter.

struct Impact {
  double t;
  int ball;
  Eigen::Vector3d q;
};

JuggleScenario assemble_batting(const JuggleOptions& o, const World& w, int n, const std::vector<Impact>& seq) {
  std::vector<std::vector<TrajectorySegment>> segments(n);
  std::vector<PaddleImpact> impacts;
  for (int b = 0; b < n; ++b) {
    const Impact* prev = nullptr;
    Eigen::Vector3d v_arrival = Eigen::Vector3d::Zero();
    for (const Impact& im : seq) {
      if (im.ball != b) continue;
      if (prev) {
        PlannedFlight f = plan_flight(w, prev->q, prev->t, im.q, im.t);
        if (!segments[b].empty())  // the first launch is not an impact: the ball was given
          impacts.push_back(make_impact(b, prev->t, prev->q, v_arrival, f.v_launch, o.ball_radius_m, o.restitution));
        v_arrival = f.v_arrival;
        segments[b].push_back(std::move(f.segment));
      }
      prev = &im;
    }
  }
  return JuggleScenario(o.name, o.duration_s, o.ball_radius_m, std::move(segments), std::move(impacts), {});
}

// Impact times with spacing uniform in [dt_lo, dt_hi], from before 0 to well
// after the end, so that every exposure in [0, duration] is covered.
std::vector<double> impact_times(SplitMix64& rng, double start, double end, double dt_lo, double dt_hi) {
  std::vector<double> t{start};
  while (t.back() < end) t.push_back(t.back() + rng.uniform(dt_lo, dt_hi));
  return t;
}

Eigen::Vector3d jitter(SplitMix64& rng, double xy, double z) {
  return {rng.uniform(-xy, xy), rng.uniform(-xy, xy), rng.uniform(-z, z)};
}

// Homes of n batted balls: a row along x, 0.3 m apart, centred on the paddle.
std::vector<Eigen::Vector3d> homes(const JuggleOptions& o, int n) {
  std::vector<Eigen::Vector3d> h;
  for (int b = 0; b < n; ++b) h.push_back(o.p_W_paddle + Eigen::Vector3d((b - 0.5 * (n - 1)) * 0.3, 0.0, 0.0));
  return h;
}

// A ball's flight time T between impacts in [T_lo, T_hi] means impact spacing
// in [T_lo / n, T_hi / n] (a flight spans n spacings).
JuggleScenario make_batting(const JuggleOptions& o, const World& w, int n, double T_lo, double T_hi, double jitter_xy,
                            double jitter_z, SplitMix64& rng) {
  const auto home = homes(o, n);
  const std::vector<double> t = impact_times(rng, -1.5, o.duration_s + 1.0 + T_hi, T_lo / n, T_hi / n);
  std::vector<Impact> seq;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const int b = static_cast<int>(k % n);
    seq.push_back({t[k], b, home[b] + jitter(rng, jitter_xy, jitter_z)});
  }
  return assemble_batting(o, w, n, seq);
}

// high: every flight's apex is so far above the top of both images that the
// ball is out of view for tau in [0.30, 0.42] s (the paper: 0.25-0.4 s, up to
// nearly 0.5 s). A symmetric flight of duration T from height z_hit rises
// g T^2 / 8, and stays above z_exit for tau = 2 sqrt(2 (apex - z_exit) / g).
JuggleScenario make_high(const JuggleOptions& o, const World& w, int n, const CameraRig& rig, SplitMix64& rng) {
  const double g = o.gravity_m_s2;
  double exit_lo = 1e9, exit_hi = -1e9;
  for (const Eigen::Vector3d& h : homes(o, n))
    for (const PinholeCamera& c : rig.cameras()) {
      const double z = view_exit_height_m(c, h.x(), h.y(), h.z(), h.z() + 20.0);
      exit_lo = std::min(exit_lo, z);
      exit_hi = std::max(exit_hi, z);
    }
  // Juggles much higher than the paper's (about 2 m) are not what high is for.
  if (exit_hi - o.p_W_paddle.z() > 4.0)
    throw std::invalid_argument(fmt::format(
        "make_juggle_scenario high: to leave every camera's view the balls would rise {:.1f} m above the paddle; "
        "the limit is 4 m",
        exit_hi - o.p_W_paddle.z()));
  const double tau_lo = 0.30, tau_hi = 0.42;
  const double z_hit = o.p_W_paddle.z();
  const double T_lo = std::sqrt(8.0 * (exit_hi + g * tau_lo * tau_lo / 8.0 - z_hit) / g);
  const double T_hi = std::sqrt(8.0 * (exit_lo + g * tau_hi * tau_hi / 8.0 - z_hit) / g);
  if (!(T_hi > T_lo))
    throw std::invalid_argument(fmt::format(
        "make_juggle_scenario high: the cameras' view tops differ too much ({:.3f} to {:.3f} m) for one apex to leave "
        "all of them for 0.30-0.42 s",
        exit_lo, exit_hi));
  // Shrink the range a little: impact-height jitter moves apexes by ~1 cm.
  const double m = 0.1 * (T_hi - T_lo);
  return make_batting(o, w, n, T_lo + m, T_hi - m, 0.02, 0.005, rng);
}

// cross: balls A (0) and B (1) are batted in turn, every P/2. Seen from
// camera 0, A flies in a near plane and B in a far one (0.4 m deeper), and
// each round they swap sides in opposite directions. Three quarters into A's
// flight (a quarter into B's) both are at the same fraction of their lateral
// path and height; B's lateral offsets are scaled by the depth ratio lambda
// and its impact plane shifted by delta = (lambda - 1)(h - z_camera), so that
// both lie on one ray of camera 0 at that instant: their images cross there.
// Camera 1, a baseline away, sees the 0.4 m depth gap as ~70 px apart.
JuggleScenario make_cross(const JuggleOptions& o, const World& w, const CameraRig& rig, SplitMix64& rng) {
  if (rig.size() < 2) throw std::invalid_argument("make_juggle_scenario cross: needs a rig of two cameras");
  const double g = o.gravity_m_s2;
  const Eigen::Vector3d c0 = rig.camera(0).centre_world();
  Eigen::Vector3d u = o.p_W_paddle - c0;
  u.z() = 0.0;
  const double d_home = u.norm();
  if (d_home < 0.8) throw std::invalid_argument("make_juggle_scenario cross: camera 0 is too close to the paddle");
  u /= d_home;
  const Eigen::Vector3d lateral(-u.y(), u.x(), 0.0);
  const double depth_gap = 0.4, s = 0.18, P = 0.9;
  const double d_a = d_home - 0.5 * depth_gap;
  const double lambda = (d_a + depth_gap) / d_a;
  const double z_hit = o.p_W_paddle.z();
  const double h_cross = z_hit + 0.75 * g * P * P / 8.0;  // 4 f (1 - f) of the rise at f = 3/4
  const double delta = (lambda - 1.0) * (h_cross - c0.z());
  Eigen::Vector3d base(c0.x(), c0.y(), z_hit);
  const std::vector<double> t = impact_times(rng, -1.5, o.duration_s + 1.0 + P, 0.5 * P - 0.003, 0.5 * P + 0.003);
  std::vector<Impact> seq;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const int b = static_cast<int>(k % 2);
    const int round = static_cast<int>(k / 2);
    const double side = (round % 2 == 0) ? -1.0 : 1.0;
    const Eigen::Vector3d q_a = base + d_a * u + side * s * lateral;
    const Eigen::Vector3d q_b = base + lambda * d_a * u - side * lambda * s * lateral + Eigen::Vector3d(0, 0, delta);
    const Eigen::Vector3d q = b == 0 ? q_a : q_b;
    seq.push_back({t[k], b, q + jitter(rng, 0.005, 0.003)});
  }
  return assemble_batting(o, w, 2, seq);
}

// five: an n-ball cascade (n odd). Throw k leaves hand k mod 2 at beat
// t_k = k * beat; ball k mod n is thrown, so each ball changes hands every
// throw. It flies to the other hand's outer catch point, is held for the
// dwell, carried inwards and thrown again n beats later.
JuggleScenario make_cascade(const JuggleOptions& o, const World& w, int n, SplitMix64& rng) {
  const double flight = 0.84, dwell = 0.26;
  const double beat = (flight + dwell) / n;
  const Eigen::Vector3d hands = o.p_W_hands;
  auto throw_point = [&](int hand) -> Eigen::Vector3d {
    return hands + Eigen::Vector3d(hand == 0 ? 0.10 : -0.10, hand == 0 ? 0.02 : -0.02, 0.0);
  };
  auto catch_point = [&](int hand) -> Eigen::Vector3d {
    return hands + Eigen::Vector3d(hand == 0 ? 0.30 : -0.30, hand == 0 ? 0.02 : -0.02, 0.02);
  };
  struct Throw {
    double t;
    Eigen::Vector3d p;
    Eigen::Vector3d catch_p;
    double catch_t;
  };
  std::vector<Throw> throws;
  const double t_first = -1.5;
  for (int k = 0; t_first + k * beat < o.duration_s + 1.5 + n * beat; ++k) {
    const int hand = k % 2;
    const double t = t_first + k * beat + rng.uniform(-0.004, 0.004);
    const Eigen::Vector3d p = throw_point(hand) + jitter(rng, 0.01, 0.01);
    const Eigen::Vector3d c = catch_point(1 - hand) + jitter(rng, 0.015, 0.015);
    throws.push_back({t, p, c, 0.0});
  }
  for (std::size_t k = 0; k + n < throws.size(); ++k)
    throws[k].catch_t = throws[k + n].t - dwell + rng.uniform(-0.01, 0.01);

  std::vector<std::vector<TrajectorySegment>> segments(n);
  std::vector<HandEvent> events;
  for (int b = 0; b < n; ++b) {
    Knot caught;
    bool holding = false;
    for (std::size_t k = b; k + n < throws.size(); k += n) {
      const Throw& th = throws[k];
      const int hand = static_cast<int>(k % 2);
      PlannedFlight f = plan_flight(w, th.p, th.t, th.catch_p, th.catch_t);
      if (holding) segments[b].push_back(hand_path(caught, Knot{th.t, th.p, f.v_launch}));
      events.push_back({th.t, b, hand, HandEventKind::kThrow, th.p, f.v_launch});
      events.push_back({th.catch_t, b, 1 - hand, HandEventKind::kCatch, th.catch_p, f.v_arrival});
      segments[b].push_back(std::move(f.segment));
      caught = Knot{th.catch_t, th.catch_p, f.v_arrival};
      holding = true;
    }
  }
  return JuggleScenario(o.name, o.duration_s, o.ball_radius_m, std::move(segments), {}, std::move(events));
}

}  // namespace

std::vector<std::string> juggle_scenario_names() { return {"one", "two", "high", "cross", "five"}; }

JuggleScenario make_juggle_scenario(const JuggleOptions& o, const CameraRig& rig) {
  if (!(o.duration_s > 0.0 && o.duration_s <= 24 * 3600.0))
    throw std::invalid_argument(fmt::format("make_juggle_scenario: duration {} s is outside (0, 86400]", o.duration_s));
  if (!(o.gravity_m_s2 > 0.0)) throw std::invalid_argument(fmt::format("make_juggle_scenario: gravity {} m/s^2 is not positive", o.gravity_m_s2));
  if (!(o.drag_per_m >= 0.0 && o.drag_per_m < 1.0))
    throw std::invalid_argument(fmt::format("make_juggle_scenario: drag {} /m is outside [0, 1)", o.drag_per_m));
  if (!(o.ball_radius_m > 0.005 && o.ball_radius_m < 0.2))
    throw std::invalid_argument(fmt::format("make_juggle_scenario: ball radius {} m is outside (0.005, 0.2)", o.ball_radius_m));
  if (!(o.restitution > 0.0 && o.restitution <= 1.0))
    throw std::invalid_argument(fmt::format("make_juggle_scenario: restitution {} is outside (0, 1]", o.restitution));
  const World w{Eigen::Vector3d(0.0, 0.0, -o.gravity_m_s2), o.drag_per_m};
  // One stream per scenario name, so that "two" and "high" with one seed do
  // not share their jitter.
  std::uint64_t name_hash = 1469598103934665603ull;
  for (char c : o.name) name_hash = (name_hash ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  SplitMix64 rng(mix_seed(o.seed, name_hash));
  auto balls_or = [&](int dflt, int lo, int hi) {
    const int n = o.balls == 0 ? dflt : o.balls;
    if (n < lo || n > hi)
      throw std::invalid_argument(fmt::format("make_juggle_scenario {}: {} balls; it takes {} to {}", o.name, n, lo, hi));
    return n;
  };
  if (o.name == "one") return make_batting(o, w, balls_or(1, 1, 1), 0.80, 0.95, 0.04, 0.02, rng);
  if (o.name == "two") return make_batting(o, w, balls_or(2, 2, 2), 0.86, 0.92, 0.03, 0.01, rng);
  if (o.name == "high") return make_high(o, w, balls_or(2, 1, 3), rig, rng);
  if (o.name == "cross") {
    balls_or(2, 2, 2);
    return make_cross(o, w, rig, rng);
  }
  if (o.name == "five") {
    const int n = balls_or(5, 3, 7);
    if (n % 2 == 0) throw std::invalid_argument(fmt::format("make_juggle_scenario five: a cascade needs an odd number of balls, not {}", n));
    return make_cascade(o, w, n, rng);
  }
  std::string names;
  for (const auto& s : juggle_scenario_names()) names += (names.empty() ? "" : ", ") + s;
  throw std::invalid_argument(fmt::format("make_juggle_scenario: unknown scenario '{}' (known: {})", o.name, names));
}

}  // namespace vigil::sim
