#include "vigil/ssl/world/chip_stage.h"

#include "vigil/ssl/filters/chip_fit.h"
#include "vigil/ssl/filters/ground_projection.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace vigil {
namespace {

constexpr int kMaxSightings = 64;
// A measured centre has one more degree of freedom than a ground
// projection: the same tail of chi-squared lies this much further out
// (99.97 %: 16.0 for 2 dof, about 18.6 for 3).
constexpr double kPointGateExtra = 2.6;

// detect_chip, through the step's memo when there is one.
ChipDecision decide_chip(const ChipContext& c, std::span<const GroundSighting> sightings, const ChipFitOptions& fit,
                         const ChipDetectOptions& o, const BallModelStraightTwoPhase* rolling) {
  return c.detect_memo ? (*c.detect_memo)(sightings, fit, o, rolling) : detect_chip(sightings, fit, o, rolling);
}

ChipFitOptions fit_options(const ChipContext& c) {
  ChipFitOptions f;
  f.gravity_m_s2 = c.o.chips.filter.gravity_m_s2;
  f.plane_z_m = c.o.contact.ball_radius_m;
  f.measurement_sigma_m = c.o.ball_filter.measurement_sigma_m;
  f.elevation_prior_deg = c.o.chips.elevation_prior_deg;
  f.elevation_sigma_deg = c.o.chips.elevation_sigma_deg;
  f.horizontal_decel_m_s2 = flight_filter_options(c.o, c.d).horizontal_decel_m_s2;
  return f;
}

// A flight starts (or starts anew): no hop of it fitted yet.
void start_hop_fits(FlightState& f) {
  f.hop_fit.clear();
  f.hop_sightings.clear();
  f.hop_fit_hops = f.filter.hops();
}

// The current hop's measured centres, or its ground projections, are all
// in: their fit joins what the hops show of the deceleration in flight.
void close_hop(const ChipContext& c, FlightState& f) {
  c.d.flight_decel.add(f.hop_fit.result());
  const HopSightings& h = f.hop_sightings;
  if (h.n > 0 && c.o.chips.learn_flight_decel_after > 0) {
    std::array<GroundSighting, HopSightings::kCapacity> s;
    for (int k = 0; k < h.n; ++k) {
      const ChipWatch::Entry& e = h.entries[k];
      s[k] = GroundSighting{e.t_s, Eigen::Vector2d(e.x_m, e.y_m), c.cameras.centre(e.camera_slot)};
    }
    c.d.flight_decel.add(fit_projected_hop(std::span(s.data(), h.n), fit_options(c)), /*has_cross=*/false);
  }
  start_hop_fits(f);
}

// A ground projection the flight took feeds the fit of its hop, as
// fit_hop does for measured centres.
void fit_projected(const ChipContext& c, FlightState& f, const BallSighting& s) {
  if (f.filter.hops() != f.hop_fit_hops) close_hop(c, f);
  f.hop_sightings.add(c.step.t_s, s.p_F_m, s.camera_slot);
}

// A measured centre of a flying ball feeds the fit of its hop; the first
// one after a bounce closes the hop before. Centres at the floor are left
// out: the ball may be in contact there, bouncing, off the parabola.
void fit_hop(const ChipContext& c, FlightState& f, TimeS t, const Eigen::Vector3d& p_F_m) {
  if (c.o.chips.learn_flight_decel_after <= 0) return;
  if (f.filter.hops() != f.hop_fit_hops) close_hop(c, f);
  if (p_F_m.z() < c.o.contact.ball_radius_m + c.o.chips.reported_lift_m) return;
  f.hop_fit.add(t, p_F_m.head<2>());
}

// The flight is over: the rolling filter takes the ball from the chip
// filter's state. aborted: the ball was lost in the air (caught, or hit
// something), so its velocity is unknown again.
void end_flight(const ChipContext& c, BallSlot& slot, bool aborted) {
  const ChipFilter& f = slot.flight.filter;
  const BallFilter::Vec4 x4 = ChipFilter::planar(f.state());
  BallFilter::Mat4 P4 = f.planar_covariance();
  if (aborted) {
    const double sv = c.o.ball_filter.init_velocity_sigma_m_s;
    P4.bottomRightCorner<2, 2>() += sv * sv * Eigen::Matrix2d::Identity();
    ++c.d.counters.chip_flights_aborted;
  } else {
    close_hop(c, slot.flight);  // (a ball lost in the air may have been hit: its hop is not fitted)
    ++c.d.counters.chip_landings;
  }
  // With chips.landed_ball_rolls, a ball that hopped to rest on the floor
  // rolls (tracker_options.h). One lost in the air may have been hit: its
  // motion is unknown, and it slides from its speed as after a kick.
  const double speed = x4.tail<2>().norm();
  const bool rolls = !aborted && c.o.chips.landed_ball_rolls;
  const double kick_speed = rolls ? speed / std::max(c.d.ball_model.k_switch, 1e-3) : speed;
  slot.filter.take_over(x4, P4, f.time(), kick_speed);
  slot.flight.active = false;
  slot.chip_watch.clear();
}

double sighting_weight(const ChipContext& c, const BallSighting& s) {
  return c.cameras.duty_confidence(s.camera_slot, s.p_F_m, c.step.t_s) / c.cameras.options().max_confidence;
}

// sightings: those the chip was recognised from, its first hop's so far
// (they join the hop's braking fit).
void take_off(const ChipContext& c, BallSlot& slot, const BallisticFit& fit, TimeS t_kick,
              std::span<const GroundSighting> sightings) {
  slot.flight.active = true;
  slot.flight.filter.init(fit, c.step.t_s, c.o.contact.ball_radius_m, c.d.chip_model, flight_filter_options(c.o, c.d));
  start_hop_fits(slot.flight);
  // Sightings carry the camera centre; the hop keeps the camera: find it.
  for (const GroundSighting& g : sightings)
    for (int cam = 0; cam < kMaxCameras; ++cam)
      if (c.cameras.centre(cam) == g.p_FC_m) {
        slot.flight.hop_sightings.add(g.t_s, g.g_F_m, cam);
        break;
      }
  slot.flight.t_kick_s = t_kick;
  slot.flight.missed_frames = 0;
  slot.flight.seen_this_step = true;
  slot.dribbler_robot = -1;
  slot.chip_watch.clear();
  ++c.d.counters.chips_detected;
}

// Turns a watch's sightings since t0 into fit input; returns how many.
int collect(const ChipContext& c, const ChipWatch& w, TimeS t0,
            std::array<GroundSighting, ChipWatch::kCapacity>& out) {
  int m = 0;
  for (int k = 0; k < w.n; ++k) {
    const ChipWatch::Entry& e = w.entries[k];
    if (e.t_s < t0) continue;
    out[m++] = GroundSighting{e.t_s, Eigen::Vector2d(e.x_m, e.y_m), c.cameras.centre(e.camera_slot)};
  }
  return m;
}

// Once a hop has been seen long enough, its bounce says how much speed the
// floor keeps (chip_stage.h; used when learn_damping_after > 0).
void measure_bounce(const ChipContext& c, FlightState& f) {
  const ChipFilter& k = f.filter;
  if (c.o.chips.learn_damping_after <= 0 || k.hops() == 0 || k.landed()) return;
  if (k.hops() != f.hop_counted) {
    f.hop_counted = k.hops();
    f.sightings_in_hop = 0;
    f.hop_measured = false;
  }
  if (f.hop_measured || ++f.sightings_in_hop < c.o.chips.damping_sightings) return;
  f.hop_measured = true;
  const double vz_in = -k.last_impact_vz_m_s();
  const double s_in = k.last_impact_speed_xy_m_s();
  if (vz_in < 1.0) return;  // low hops: the ratio is mostly noise
  const double vz_out = k.velocity().z() + c.o.chips.filter.gravity_m_s2 * (k.time() - k.last_bounce_time());
  ChipDampingEstimate& e = c.d.chip_damping;
  e.z_sum += std::clamp(vz_out / vz_in, 0.1, 0.95);
  ++e.z_n;
  if (s_in > 0.5) {
    const double r = std::clamp(k.velocity().head<2>().norm() / s_in, 0.2, 1.0);
    if (k.hops() == 1) {
      e.xy_first_sum += r;
      ++e.xy_first_n;
    } else {
      e.xy_other_sum += r;
      ++e.xy_other_n;
    }
  }
  const int n = c.o.chips.learn_damping_after;
  BallModelChipFixedLoss& m = c.d.chip_model;
  if (e.z_n >= n) m.damping_z = e.z_sum / e.z_n;
  if (e.xy_first_n >= n) m.damping_xy_first_hop = e.xy_first_sum / e.xy_first_n;
  if (e.xy_other_n >= n) m.damping_xy_other_hops = e.xy_other_sum / e.xy_other_n;
}

// A ball pushed or dribbled by a robot is on the floor, however well a
// parabola fits its path (it keeps its speed, as a chip's ground projection
// does and a rolling ball does not). A chip flying long enough to be
// recognised is well clear of its kicker.
bool on_robot(const ChipContext& c, const BallSlot& slot) {
  return slot.dribbler_robot >= 0 || touching_robot(slot.filter.position(), c.bodies, c.o.contact, 0.02);
}

// A flying ball seen by a source that reports heights, but not where its
// flight goes: it was hit in the air (by a robot, or kicked again). Its
// nearest measured centre within reach starts the flight anew, the
// velocity as unknown as after a kick. (From ground projections alone a
// sighting off the flight says nothing certain about the height: those
// flights are given up after max_missed_frames instead.)
bool restart_flight_at_measured_centre(const ChipContext& c, BallSlot& slot, std::span<bool> used,
                                       std::span<bool> claimed) {
  FlightState& f = slot.flight;
  const double reach = c.o.kick_reach_m(c.step.t_s - slot.t_last_seen_s);
  int best = -1;
  double best_d = reach;
  for (int i = 0; i < static_cast<int>(used.size()); ++i) {
    const BallSighting& s = c.step.ball_sightings[i];
    if (used[i] || std::isnan(s.z_m)) continue;
    if (s.joined >= 0 && s.joined < static_cast<int>(claimed.size()) && claimed[s.joined]) continue;
    const double d = (Eigen::Vector3d(s.p_F_m.x(), s.p_F_m.y(), s.z_m) - f.filter.position()).norm();
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  if (best < 0) return false;
  const BallSighting& s = c.step.ball_sightings[best];
  ChipFilter::Vec6 x = f.filter.state();
  x.head<3>() << s.p_F_m, std::max(s.z_m, c.o.contact.ball_radius_m);
  const double sp = c.o.chips.filter.point_sigma_m, sv = c.o.ball_filter.init_velocity_sigma_m_s;
  ChipFilter::Mat6 P = ChipFilter::Mat6::Zero();
  P.diagonal() << sp * sp, sp * sp, sp * sp, sv * sv, sv * sv, sv * sv;
  f.filter.init_state(x, P, c.step.t_s, c.o.contact.ball_radius_m);
  start_hop_fits(f);  // the hop it was hit in is not a free one
  f.t_kick_s = slot.t_last_seen_s;
  used[best] = true;
  for (int i = 0; i < static_cast<int>(used.size()); ++i)  // the other cameras' views of the same centre
    if (c.step.ball_sightings[i].joined == s.joined) used[i] = true;
  if (s.joined >= 0 && s.joined < static_cast<int>(claimed.size())) claimed[s.joined] = true;
  ++c.d.counters.flights_restarted;
  return true;
}

// A flight whose ball is still seen beside it but no longer inside its
// gate has drifted off the ball: a hop that left its bounce faster than the
// damping in use says, a one-camera flight whose height the first frames
// got wrong. The gate then turns away the very sightings that would set it
// right, and after max_missed_frames the flight would be given up while the
// ball is still in the air (the rolling filter then takes it at its ground
// projection). Before that: fit the current hop's own sightings and this
// frame's near the flight with a parabola (from the hop's first sighting,
// on the floor then) and go on from the fit when it explains them within
// the noise. A ball hit in the air fails that test and is given up as
// before.
bool refit_drifted_flight(const ChipContext& c, BallSlot& slot, std::span<bool> used, std::span<bool> claimed) {
  FlightState& f = slot.flight;
  const RefitOptions& ro = c.o.chips.refit;
  if (!ro.enabled || f.filter.hops() != f.hop_fit_hops || f.hop_sightings.n < ro.min_hop_sightings) return false;
  // The hop's sightings, then this frame's near the flight; each with the
  // camera slot it came from.
  constexpr int kMax = HopSightings::kCapacity + kMaxCameras;
  std::array<GroundSighting, kMax> s;
  std::array<int, kMax> camera_of{};
  int n = 0;
  for (int k = 0; k < f.hop_sightings.n; ++k, ++n) {
    const ChipWatch::Entry& e = f.hop_sightings.entries[static_cast<std::size_t>(k)];
    s[static_cast<std::size_t>(n)] = GroundSighting{e.t_s, Eigen::Vector2d(e.x_m, e.y_m), c.cameras.centre(e.camera_slot)};
    camera_of[static_cast<std::size_t>(n)] = e.camera_slot;
  }
  // This frame's sightings near the flight, one per camera (the nearest).
  std::array<int, kMaxCameras> near_of_camera;
  near_of_camera.fill(-1);
  std::array<double, kMaxCameras> near_d;
  near_d.fill(ro.radius_m);
  for (int i = 0; i < static_cast<int>(used.size()); ++i) {
    const BallSighting& b = c.step.ball_sightings[static_cast<std::size_t>(i)];
    if (used[static_cast<std::size_t>(i)] || !std::isnan(b.z_m)) continue;
    const Eigen::Vector3d centre = c.cameras.centre(b.camera_slot);
    if (centre.z() <= f.filter.position().z() + 0.1) continue;
    const double d = (ground_projection(f.filter.position(), centre, c.o.contact.ball_radius_m) - b.p_F_m).norm();
    if (d < near_d[static_cast<std::size_t>(b.camera_slot)]) {
      near_d[static_cast<std::size_t>(b.camera_slot)] = d;
      near_of_camera[static_cast<std::size_t>(b.camera_slot)] = i;
    }
  }
  const int before = n;
  for (int i : near_of_camera) {
    if (i < 0) continue;
    const BallSighting& b = c.step.ball_sightings[static_cast<std::size_t>(i)];
    s[static_cast<std::size_t>(n)] = GroundSighting{c.step.t_s, b.p_F_m, c.cameras.centre(b.camera_slot)};
    camera_of[static_cast<std::size_t>(n++)] = b.camera_slot;
  }
  if (n == before) return false;  // nothing seen near it: a miss, not a drift
  // The chip test's fit, but with the chip filter's noise on a ground
  // projection (5 mm, not the rolling ball's 3: chip_filter.h says why) and
  // none of its launch priors: a hop starts at a bounce, at an angle the
  // kicker did not choose.
  const ChipFilterOptions flight = flight_filter_options(c.o, c.d);
  ChipFitOptions fo = fit_options(c);
  fo.measurement_sigma_m = flight.measurement_sigma_m;
  fo.elevation_sigma_deg = 0.0;
  // The hop's first frame may still be before its bounce (the filter
  // bounced where it believed the floor was reached): without it, and
  // without the first two, if the whole hop does not fit. The height prior
  // at the first sighting (on the floor) only holds for the first.
  BallisticFit fit;
  for (int skip_frames = 0; skip_frames <= 2 && !fit.ok; ++skip_frames) {
    int first = 0;
    for (int dropped = 0; dropped < skip_frames && first < before; ++dropped) {
      const TimeS t_first = s[static_cast<std::size_t>(first)].t_s;
      while (first < before && s[static_cast<std::size_t>(first)].t_s == t_first) ++first;
    }
    if (n - first < ro.min_hop_sightings) break;
    // Two cameras at least, twice each: one camera alone leaves the height
    // to the priors, no better than the flight it would replace.
    std::array<int, kMaxCameras> per_camera{};
    for (int k = first; k < n; ++k) ++per_camera[static_cast<std::size_t>(camera_of[static_cast<std::size_t>(k)])];
    if (std::count_if(per_camera.begin(), per_camera.end(), [](int m) { return m >= 2; }) < 2) break;
    const std::span<const GroundSighting> all(s.data() + first, static_cast<std::size_t>(n - first));
    const SightingSpan span = sighting_span(all);
    if (span.length_s() < c.o.chips.detect.min_span_s) break;
    fo.z0_prior_sigma_m = skip_frames == 0 ? ChipFitOptions{}.z0_prior_sigma_m : 0.0;
    const BallisticFit candidate = fit_ballistic(all, span.first_s, fo);
    if (!candidate.ok) continue;
    const int dof = std::max(2 * static_cast<int>(all.size()) - 6 + (fo.z0_prior_sigma_m > 0.0 ? 1 : 0), 1);
    if (candidate.chi2 / dof > c.o.chips.detect.max_chi2_per_dof) continue;
    if (candidate.position_at(c.step.t_s, fo.gravity_m_s2).z() < c.o.contact.ball_radius_m) continue;  // landed already
    fit = candidate;
  }
  if (!fit.ok) return false;
  f.filter.refit(fit, c.step.t_s, c.d.chip_model, flight);
  for (int i : near_of_camera) {
    if (i < 0) continue;
    const BallSighting& b = c.step.ball_sightings[static_cast<std::size_t>(i)];
    used[static_cast<std::size_t>(i)] = true;
    if (b.joined >= 0 && b.joined < static_cast<int>(claimed.size())) claimed[b.joined] = true;
    fit_projected(c, f, b);
  }
  ++c.d.counters.flights_refitted;
  return true;
}

}  // namespace

ChipFilterOptions flight_filter_options(const TrackerOptions& o, const TrackerData& d) {
  ChipFilterOptions f = o.chips.filter;
  const int after = o.chips.learn_flight_decel_after;
  const FlightDecelerationEstimate& e = d.flight_decel;
  if (after <= 0 || e.hops() < after) return f;
  f.horizontal_decel_m_s2 = std::max(e.decel_m_s2(), 0.0);
  // The process noise stands for what the model does not know: less, once
  // the hops have shown the deceleration (never more than without it).
  f.accel_sigma_m_s2 = std::min(f.accel_sigma_m_s2, e.unmodelled_accel_sigma_m_s2());
  return f;
}

bool predict_flight(const ChipContext& c, BallSlot& slot) {
  if (!slot.flight.active) return false;
  slot.flight.seen_this_step = false;
  slot.flight.filter.predict(c.step.t_s, c.d.chip_model, flight_filter_options(c.o, c.d));
  if (slot.flight.filter.landed()) {
    end_flight(c, slot, /*aborted=*/false);
    return false;
  }
  return true;
}

void associate_flights(const ChipContext& c, std::span<bool> claimed) {
  const int n = std::min<int>(static_cast<int>(c.step.ball_sightings.size()), kMaxSightings);
  std::array<bool, kMaxSightings> used{};
  for (BallSlot& slot : c.d.balls) {
    if (!slot.active || !slot.flight.active) continue;
    FlightState& f = slot.flight;
    const ChipFilterOptions flight = flight_filter_options(c.o, c.d);
    bool expected = false;
    bool seen = false;
    // One camera at a time: each has its own projection of the same ball
    // (or reports the ball's centre itself, with its height).
    for (int cam = 0; cam < kMaxCameras; ++cam) {
      if (!(c.step.camera_mask >> cam & 1u)) continue;
      const Eigen::Vector3d centre = c.cameras.centre(cam);
      if (centre.z() <= f.filter.position().z() + 0.1) continue;
      const Eigen::Vector2d g = ground_projection(f.filter.position(), centre, c.o.contact.ball_radius_m);
      if (c.cameras.covers(cam, g, c.step.t_s)) expected = true;
      int best = -1;
      kalman::Innovation<2> best_in;
      best_in.nis = c.o.chips.gate_chi2;
      int best_point = -1;
      kalman::Innovation<3> best_point_in;
      best_point_in.nis = c.o.chips.gate_chi2 + kPointGateExtra;
      for (int i = 0; i < n; ++i) {
        const BallSighting& s = c.step.ball_sightings[i];
        if (s.camera_slot != cam || used[i]) continue;
        if (!std::isnan(s.z_m)) {
          const Eigen::Vector3d p(s.p_F_m.x(), s.p_F_m.y(), s.z_m);
          const auto in = f.filter.innovation_point(p, sighting_weight(c, s), flight);
          if (in.nis < best_point_in.nis) {
            best_point_in = in;
            best_point = i;
          }
          continue;
        }
        const auto in = f.filter.innovation(s.p_F_m, centre, sighting_weight(c, s), flight);
        if (in.nis < best_in.nis) {
          best_in = in;
          best = i;
        }
      }
      if (best_point >= 0) {
        best = best_point;
        f.filter.update_point(best_point_in);
        const BallSighting& s = c.step.ball_sightings[best];
        fit_hop(c, f, c.step.t_s, Eigen::Vector3d(s.p_F_m.x(), s.p_F_m.y(), s.z_m));
      } else if (best >= 0) {
        f.filter.update(centre, best_in);
        fit_projected(c, f, c.step.ball_sightings[best]);
      } else {
        continue;
      }
      const BallSighting& s = c.step.ball_sightings[best];
      used[best] = true;
      if (s.joined >= 0 && s.joined < static_cast<int>(claimed.size())) claimed[s.joined] = true;
      seen = true;
    }
    if (!seen) seen = restart_flight_at_measured_centre(c, slot, std::span(used.data(), n), claimed);
    if (!seen && expected) seen = refit_drifted_flight(c, slot, std::span(used.data(), n), claimed);
    if (seen) {
      f.missed_frames = 0;
      f.seen_this_step = true;
      slot.seen_this_step = true;
      measure_bounce(c, f);
    } else if (expected && ++f.missed_frames > c.o.chips.max_missed_frames) {
      end_flight(c, slot, /*aborted=*/true);
    }
  }
}

void start_chip_watch(const ChipContext& c, BallSlot& slot) {
  if (!c.o.chips.enabled || slot.flight.active) return;
  slot.chip_watch.anchor(c.step.t_s);
}

// A source that reports heights shows the ball off the floor: it flies
// from the rolling state, its height measured. The velocity is as unknown
// as after a kick (the ball just left the floor, often off a robot); the
// next sightings pin it down.
void take_off_measured(const ChipContext& c, BallSlot& slot, double z_m) {
  const BallFilter::Vec4& x4 = slot.filter.state();
  const BallFilter::Mat4 P4 = slot.filter.covariance_with_gap(c.o.ball_filter);
  ChipFilter::Vec6 x;
  x << x4(0), x4(1), z_m, x4(2), x4(3), 0.0;
  ChipFilter::Mat6 P = ChipFilter::Mat6::Zero();
  const int planar[4] = {0, 1, 3, 4};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) P(planar[i], planar[j]) = P4(i, j);
  const double sz = c.o.chips.filter.point_sigma_m, sv = c.o.ball_filter.init_velocity_sigma_m_s;
  P(2, 2) = sz * sz;
  for (int k = 3; k < 6; ++k) P(k, k) += sv * sv;
  slot.flight.active = true;
  slot.flight.filter.init_state(x, P, slot.filter.time(), c.o.contact.ball_radius_m);
  start_hop_fits(slot.flight);
  slot.flight.t_kick_s = slot.t_last_seen_s;
  slot.flight.missed_frames = 0;
  slot.flight.seen_this_step = true;
  slot.dribbler_robot = -1;
  slot.chip_watch.clear();
  ++c.d.counters.flights_from_heights;
}

// Where the ball was last seen before an anchor (a kick, a bounce off a
// robot), if within max_gap_s of it: on the floor, where a chip from the
// anchor starts. None for a new hypothesis, or after a gap.
std::optional<LaunchPoint> launch_before(const ChipWatch& w, TimeS t0, double max_gap_s) {
  for (int k = w.n - 1; k >= 0; --k) {
    const ChipWatch::Entry& e = w.entries[k];
    if (e.t_s >= t0) continue;
    if (t0 - e.t_s > max_gap_s) return std::nullopt;
    return LaunchPoint{e.t_s, Eigen::Vector2d(e.x_m, e.y_m)};
  }
  return std::nullopt;
}

void watch_for_chip(const ChipContext& c, BallSlot& slot, int observation) {
  ChipWatch& w = slot.chip_watch;
  if (!c.o.chips.enabled || slot.flight.active) return;
  for (const BallSighting& s : c.step.ball_sightings) {
    if (s.joined == observation && s.z_m > c.o.contact.ball_radius_m + c.o.chips.reported_lift_m) {
      take_off_measured(c, slot, s.z_m);
      return;
    }
  }
  // Sightings are kept all the time (cheap): the anchor they are fitted
  // from may come after them only in order, never in time.
  // A source that reports heights (grSim without projection) shows a
  // flying ball where it is: nothing to untangle, and no chip filter.
  for (const BallSighting& s : c.step.ball_sightings)
    if (s.joined == observation && std::isnan(s.z_m)) w.add(c.step.t_s, s.p_F_m, s.camera_slot);
  if (!w.watching(c.step.t_s, c.o.chips.watch_s)) return;
  if (on_robot(c, slot)) return;

  std::array<GroundSighting, ChipWatch::kCapacity> sightings;
  // The floor hypothesis stays fit_rolling here: an anchor may be a bounce
  // off a robot, after which the ball rolls on (the kick watch knows kicks).
  ChipDetectOptions detect = c.o.chips.detect;
  detect.kicked_floor = false;
  for (int a = 0; a < w.n_anchors; ++a) {
    const TimeS t0 = w.anchors[a];
    if (c.step.t_s - t0 > c.o.chips.watch_s) break;
    const int m = collect(c, w, t0, sightings);
    if (m < c.o.chips.detect.min_sightings) continue;  // an older anchor has more
    ChipFitOptions fit = fit_options(c);
    if (c.o.chips.launch_from_anchor) fit.launch = launch_before(w, t0, c.o.chips.detect.max_launch_gap_s);
    const ChipDecision decision = decide_chip(c, std::span(sightings.data(), m), fit, detect, &c.d.ball_model);
    if (!decision.chip) continue;
    take_off(c, slot, decision.ballistic, t0, std::span(sightings.data(), m));
    w.clear();
    return;
  }
}

void start_kick_watch(const ChipContext& c, const BallSlot& kicked) {
  if (!c.o.chips.enabled) return;
  KickWatch& k = c.d.kick_watch;
  // The same ball "kicked" again soon after (option keep_first_kick_s): a
  // chip's ground projection runs away from the rolling filter, which then
  // sees a kick where there was none, from a point on the projection. The
  // first kick point is the launch; a watch from the later one would test
  // the chip against a launch point in the air. The later kick is kept as
  // an anchor: had it been a real one on the floor, its sightings still
  // teach the slide (learn_slide).
  if (k.active && k.track_id == kicked.track_id && c.step.t_s - k.t_kick_s <= c.o.chips.keep_first_kick_s) {
    k.watch.anchor(c.step.t_s);
    return;
  }
  k.active = true;
  k.track_id = kicked.track_id;
  k.p_kick_m = kicked.p_last_seen_m;
  k.t_kick_s = kicked.t_last_seen_s;
  k.watch.clear();
  k.watch.anchor(c.step.t_s);
  k.p_chip = 0.0;  // a new kick: nothing known of it yet
  k.earlier_launch_s = std::numeric_limits<double>::quiet_NaN();
  k.earlier_searched_at = 0;
}

// A kick watch ended without a chip: its sightings are a kick on the floor.
// If they were seen from the kick's first frames, fit the slide
// deceleration and fold it into the estimate (published values can be far
// off: grSim says -14 m/s^2, its ball slides at about -10).
void learn_slide(const ChipContext& c, const KickWatch& k) {
  const int after = c.o.chips.learn_slide_after;
  if (after <= 0 || k.watch.n < 12) return;
  const TimeS t0 = k.watch.anchors[0];
  // Kicked during a gap: its start is unknown. (A later anchor is a kick
  // seen again while watched, from the frame after its last sighting.)
  if (k.watch.n_anchors == 1 && t0 - k.t_kick_s > 0.035) return;
  std::array<GroundSighting, ChipWatch::kCapacity> sightings;
  const int m = collect(c, k.watch, t0, sightings);
  if (m < 12) return;
  const std::span<const GroundSighting> s(sightings.data(), m);
  ChipFitOptions fit = fit_options(c);
  // The slide starts at the kick, between the last sighting before it and
  // the first after (chip_fit.h).
  const SlideFit slide = fit_slide_from_kick(s, k.p_kick_m, k.t_kick_s, t0, c.d.ball_model, fit);
  const FlatFit& kicked = slide.fit;
  const double acc = slide.acc_slide_m_s2, chi2 = kicked.chi2;
  // Only clean kicks: consistent with the noise, fast enough to slide for
  // a few frames, not at the search's ends, and determining the value (a
  // slide seen too briefly leaves the chi2 flat: its minimum is noise).
  if (!kicked.ok || !(chi2 <= 2.0 * (2 * m - 5)) || kicked.v0_m_s.norm() < 1.5 || acc < -29.0 || acc > -1.0) return;
  if (!(slide.sigma_m_s2 <= c.o.chips.learn_slide_max_sigma_m_s2)) return;
  SlideEstimate& e = c.d.slide;
  e.add(acc, slide.sigma_m_s2);
  if (e.kicks() >= after) c.d.ball_model.acc_slide_m_s2 = e.acc_slide_m_s2();
}

// Whether a kicker put the ball in motion: the speed its sightings show
// after the kick (fit_flat at the first sighting) against the one its
// hypothesis' sightings showed before (the latest and one at least two
// frames older, from one camera). A kick puts energy in: the ball leaves
// faster than it came, by more than a few frames' noise on the speeds. The
// kick detector also fires on a ball that bounced off a robot (which keeps
// rolling in grSim and the simulator) or that a wrong association jolted;
// only a ball really kicked may be held to the kicked floor hypothesis
// (chip_fit.h, fit_kicked_slide), which has it slide from the kick.
bool really_kicked(const ChipContext& c, const KickWatch& k, std::span<const GroundSighting> after,
                   const ChipFitOptions& fit) {
  const BallSlot* slot = nullptr;
  for (const BallSlot& b : c.d.balls)
    if (b.active && b.track_id == k.track_id) slot = &b;
  if (!slot || after.empty()) return false;
  const ChipWatch& w = slot->chip_watch;
  int last = -1;
  for (int e = w.n - 1; e >= 0; --e)
    if (w.entries[e].t_s <= k.t_kick_s + 1e-6) {
      last = e;
      break;
    }
  // (Not known once the watch's newest entries have pushed those out, or
  // after a gap: then the ball may have been rolling like this before.)
  std::optional<Eigen::Vector2d> v_before;
  if (last >= 0) {
    const ChipWatch::Entry& b = w.entries[last];
    for (int e = last - 1; e >= 0; --e) {
      const ChipWatch::Entry& a = w.entries[e];
      const double dt = b.t_s - a.t_s;
      if (a.camera_slot != b.camera_slot || dt < 0.03) continue;
      if (dt > 0.2) break;
      v_before = Eigen::Vector2d(b.x_m - a.x_m, b.y_m - a.y_m) / dt;
      break;
    }
  }
  if (!v_before) return false;
  const FlatFit f = fit_flat(after, sighting_span(after).first_s, fit);
  if (!f.ok) return false;
  return f.v0_m_s.norm() - v_before->norm() >= 0.5;
}

namespace {

// Not yet a chip by the test's margin: the posterior probability that it
// is one, from the two hypotheses' -2 log-likelihoods (their chi2, priors
// included) and the share of kicks that were chips. 0 when the parabola
// failed its own tests (no floor fit then).
double soft_chip_probability(const ChipContext& c, const ChipDecision& d) {
  if (!c.o.chips.soft_decision || !d.ballistic.ok || !d.flat.ok) return 0.0;
  const double prior = c.d.kick_outcomes.chip_share();
  const double log_odds =
      std::log(prior / (1.0 - prior)) + 0.5 * (d.flat.chi2 - d.ballistic.chi2 - c.o.chips.soft_gain_offset);
  return 1.0 / (1.0 + std::exp(-std::clamp(log_odds, -50.0, 50.0)));
}

}  // namespace

namespace {

// A launch earlier than the detected kick, and the decision from it.
struct EarlierLaunch {
  ChipDecision decision;
  TimeS t_launch_s = 0.0;
  int m = 0;
  std::array<GroundSighting, ChipWatch::kCapacity> sightings;
};

double chi2_gain(const ChipDecision& d) {
  return d.ballistic.ok && d.flat.ok ? d.flat.chi2 - d.ballistic.chi2 : -std::numeric_limits<double>::infinity();
}

// A chip kicked towards a camera's nadir rises while its ground projection
// there barely changes speed (the rise pushes the projection back): the
// rolling filter sees the kick frames late (chips_proj's chip at 18.95 s:
// 1.7 m/s before, the projection 2.0 m/s after, the kick seen 6 frames on),
// and the kick watch's launch point is then on the projection of a ball in
// the air, from which no parabola fits. Each frame of the kicked ball's
// own sightings up to chips.kick_lookback_s before the detected kick is
// tried as the launch, the parabola fitted to its sightings since then and
// the watch's. Its rival is what the tracker already believed: the ball
// rolled up to the detected kick (fit_rolling on the sightings before it)
// and was kicked along the floor there (fit_rolling on the watch's: the
// looser floor hypothesis, so that a parabola wins only by its own fit).
// The best of the launches must also pay for having been chosen from
// several: 2 ln(K) in chi2 for K launches tried. Each try is a
// Gauss-Newton fit: all of them are tried on the watch's first steps and
// then after every kSearchEvery new sightings, and between those only the
// best launch of the last search (a chip's launch does not move; its fit
// only sharpens).
constexpr int kSearchEvery = 3;

std::optional<EarlierLaunch> earlier_launch(const ChipContext& c, const BallSlot& kicked, KickWatch& k,
                                            std::span<const GroundSighting> after, const ChipFitOptions& fit0,
                                            ChipDetectOptions detect) {
  const double lookback = c.o.chips.kick_lookback_s;
  if (!(lookback > 0.0) || after.size() < 3) return std::nullopt;
  const int m_watch = static_cast<int>(after.size());
  const bool search = k.earlier_searched_at == 0 || m_watch >= k.earlier_searched_at + kSearchEvery;
  if (!search && std::isnan(k.earlier_launch_s)) return std::nullopt;  // the last search found none
  ChipFitOptions free_fit = fit0;
  free_fit.launch.reset();
  std::optional<FlatFit> floor_after;  // fitted once a launch's parabola passes its own tests
  detect.kicked_floor = false;
  const ChipWatch& w = kicked.chip_watch;
  std::optional<EarlierLaunch> best;
  int tried = 0, candidates = 0;
  EarlierLaunch trial;
  std::array<GroundSighting, ChipWatch::kCapacity> before;
  TimeS last_frame = std::numeric_limits<double>::quiet_NaN();
  for (int e = w.n - 1; e >= 0; --e) {
    const ChipWatch::Entry& cand = w.entries[e];
    if (cand.t_s >= k.t_kick_s - 1e-6) continue;  // the detected launch is the watch's own decision
    if (k.t_kick_s - cand.t_s > lookback) break;
    if (cand.t_s == last_frame) continue;  // one launch per frame
    last_frame = cand.t_s;
    ++candidates;
    if (!search && cand.t_s != k.earlier_launch_s) continue;
    ++tried;
    // The kicked ball's sightings after this launch up to the detected
    // kick, then the watch's.
    int n_before = 0;
    for (int j = 0; j < w.n; ++j) {
      const ChipWatch::Entry& g = w.entries[j];
      if (g.t_s <= cand.t_s + 1e-6 || g.t_s > k.t_kick_s + 1e-6) continue;
      before[n_before++] = GroundSighting{g.t_s, Eigen::Vector2d(g.x_m, g.y_m), c.cameras.centre(g.camera_slot)};
    }
    // (Beyond the array's capacity the watch's newest are left out: a
    // launch that needs more frames than that to show is no late kick.)
    int m = 0;
    for (int j = 0; j < n_before; ++j) trial.sightings[m++] = before[j];
    for (const GroundSighting& g : after)
      if (m < ChipWatch::kCapacity) trial.sightings[m++] = g;
    ChipFitOptions fit = fit0;
    fit.launch = LaunchPoint{cand.t_s, Eigen::Vector2d(cand.x_m, cand.y_m)};
    trial.decision =
        detect_chip(std::span<const GroundSighting>(trial.sightings.data(), m), fit, detect, &c.d.ball_model);
    if (!trial.decision.ballistic.ok || !trial.decision.flat.ok) continue;  // the parabola failed its own tests
    if (!floor_after) floor_after = fit_rolling(after, sighting_span(after).first_s, c.d.ball_model, free_fit);
    if (!floor_after->ok) return std::nullopt;
    // Two sightings or fewer before the kick: any straight roll fits them.
    double floor_before = 0.0;
    if (n_before >= 3) {
      const FlatFit f = fit_rolling(std::span<const GroundSighting>(before.data(), n_before), before[0].t_s,
                                    c.d.ball_model, free_fit);
      if (!f.ok) continue;
      floor_before = f.chi2;
    }
    trial.decision.flat.chi2 = floor_before + floor_after->chi2;
    if (best && !(chi2_gain(trial.decision) > chi2_gain(best->decision))) continue;
    trial.t_launch_s = cand.t_s;
    trial.m = m;
    best = trial;
  }
  if (search) {
    k.earlier_searched_at = m_watch;
    k.earlier_launch_s = best ? best->t_launch_s : std::numeric_limits<double>::quiet_NaN();
  }
  if (!best) return std::nullopt;
  // The price of the choice is that of the last search's, over all its
  // candidates.
  best->decision.flat.chi2 -= 2.0 * std::log(static_cast<double>(std::max(candidates, 1)));
  best->decision.chip = chi2_gain(best->decision) >= detect.min_chi2_gain;
  return best;
}

}  // namespace

// The soft decision's floor fit takes the slide deceleration in use
// instead of searching it (one rolling fit instead of 15): it runs on every
// frame of a kick's first few, which hardly tell the slide anyway. (The
// search there cost 8-12 % of the tracker's work per camera packet on the
// match; without it chips_proj 18.73 -> 18.71 mm, every other figure the
// same.)
constexpr int kSoftSlideSearch = 0;

void watch_kick(const ChipContext& c, std::span<const bool> flight_claimed) {
  KickWatch& k = c.d.kick_watch;
  if (!k.active) return;
  if (!k.watch.watching(c.step.t_s, c.o.chips.watch_s)) {
    k.active = false;
    k.p_chip = 0.0;
    ++c.d.kick_outcomes.floor;
    learn_slide(c, k);
    return;
  }
  // In reach: no kick is faster than max_speed, and a ground projection
  // runs ahead of its ball by up to about half again.
  const double reach =
      1.5 * c.o.ball_filter.max_speed_m_s * (c.step.t_s - k.t_kick_s) + 2.0 * c.o.balls.kick_reach_margin_m;
  for (int cam = 0; cam < kMaxCameras; ++cam) {
    if (!(c.step.camera_mask >> cam & 1u)) continue;
    // This camera's latest sighting in the watch: the chip continues from it.
    Eigen::Vector2d from = k.p_kick_m;
    for (int e = k.watch.n - 1; e >= 0; --e) {
      if (k.watch.entries[e].camera_slot != cam) continue;
      from = Eigen::Vector2d(k.watch.entries[e].x_m, k.watch.entries[e].y_m);
      break;
    }
    const BallSighting* best = nullptr;
    double best_d = std::numeric_limits<double>::infinity();
    for (const BallSighting& s : c.step.ball_sightings) {
      if (s.camera_slot != cam || !std::isnan(s.z_m)) continue;
      if (s.joined >= 0 && s.joined < static_cast<int>(flight_claimed.size()) && flight_claimed[s.joined]) continue;
      if ((s.p_F_m - k.p_kick_m).norm() > reach) continue;
      const double d = (s.p_F_m - from).norm();
      if (d < best_d) {
        best_d = d;
        best = &s;
      }
    }
    if (best) k.watch.add(c.step.t_s, best->p_F_m, cam);
  }
  std::array<GroundSighting, ChipWatch::kCapacity> sightings;
  // From the first kick: the later anchors are the same ball "kicked" again.
  int m = collect(c, k.watch, k.watch.anchors[k.watch.n_anchors - 1], sightings);
  const int hard_min = std::min(c.o.chips.detect.min_sightings, c.o.chips.detect.min_sightings_launched);
  const int soft_min = c.o.chips.soft_decision ? std::min(hard_min, c.o.chips.soft_min_sightings) : hard_min;
  if (m < soft_min) return;
  ChipFitOptions fit = fit_options(c);
  fit.launch = LaunchPoint{k.t_kick_s, k.p_kick_m};
  ChipDetectOptions detect = c.o.chips.detect;
  // Fewer sightings, or a shorter span, than the test needs: only the soft
  // decision, from whatever the sightings already say. (Two cameras give
  // the test its sightings in two frames, but not its span: a chip seen so
  // had its parabola's output held back until the third frame.)
  auto too_few = [&] {
    return m < hard_min ||
           sighting_span(std::span<const GroundSighting>(sightings.data(), m)).length_s() < c.o.chips.detect.min_span_s;
  };
  bool soft_only = too_few();
  if (soft_only) {
    detect.min_sightings = detect.min_sightings_launched = m;
    detect.min_span_s = 0.0;
    detect.slide_search_iterations = kSoftSlideSearch;
  }
  if (!really_kicked(c, k, std::span<const GroundSighting>(sightings.data(), m), fit)) {
    // No energy put in (a bounce off a robot, a jolt of the association),
    // or not known: the ball may be rolling already, and the floor
    // hypothesis must allow that.
    detect.kicked_floor = false;
  }
  ChipDecision decision = decide_chip(c, std::span(sightings.data(), m), fit, detect, &c.d.ball_model);
  BallSlot* kicked = nullptr;
  for (BallSlot& slot : c.d.balls)
    if (slot.active && slot.track_id == k.track_id) kicked = &slot;
  TimeS t_launch = k.watch.anchors[k.watch.n_anchors - 1];
  if (!decision.chip && kicked) {
    const std::optional<EarlierLaunch> e =
        earlier_launch(c, *kicked, k, std::span<const GroundSighting>(sightings.data(), m), fit, detect);
    if (e && chi2_gain(e->decision) > chi2_gain(decision)) {
      decision = e->decision;
      t_launch = e->t_launch_s;
      std::copy_n(e->sightings.begin(), e->m, sightings.begin());
      m = e->m;
      soft_only = too_few();  // the sightings since the earlier launch may be enough for the test
    }
  }
  if (!decision.chip || soft_only) {
    k.p_chip = soft_chip_probability(c, decision);
    if (k.p_chip > 0.0) k.tentative = decision.ballistic;
    return;
  }
  k.p_chip = 0.0;
  ++c.d.kick_outcomes.chips;
  if (!kicked && c.d.primary >= 0) kicked = &c.d.balls[c.d.primary];
  k.active = false;
  if (!kicked || kicked->flight.active) return;  // gone, or another watch saw it first
  if (on_robot(c, *kicked)) return;
  take_off(c, *kicked, decision.ballistic, t_launch, std::span(sightings.data(), m));
  kicked->seen_this_step = true;
}

bool hop_off_wall(const ChipContext& c, BallSlot& slot, const WallBounce& b, int observation) {
  const WallOptions& o = c.o.walls;
  const double g = c.o.chips.filter.gravity_m_s2;
  if (!c.o.chips.enabled || slot.flight.active || b.hop_vz_m_s * b.hop_vz_m_s / (2.0 * g) < o.min_hop_height_m)
    return false;
  // The prior at the contact: where the rolling filter had the ball, and
  // the wall model's velocity with its spread (restitution along the
  // normal, the kept share along the wall, the climb's upward speed).
  ChipFilter::Vec6 x;
  const double r = c.o.contact.ball_radius_m;
  x << b.p_contact_m, r + 1e-4, b.v_out_m_s, b.hop_vz_m_s;
  const Eigen::Vector2d n = b.normal;
  const Eigen::Vector2d t(-n.y(), n.x());
  const double vn = b.normal_speed_m_s;
  const double vt = std::abs(b.v_in_m_s.dot(t));
  const double sn = o.restitution_sigma * vn, st = o.tangential_keep_sigma * vt + 0.05, sz = o.hop_sigma * vn;
  ChipFilter::Mat6 P = ChipFilter::Mat6::Zero();
  P.topLeftCorner<2, 2>() = slot.filter.covariance_with_gap(c.o.ball_filter).topLeftCorner<2, 2>();
  P(2, 2) = 1e-6;
  P.block<2, 2>(3, 3) = sn * sn * n * n.transpose() + st * st * t * t.transpose();
  P(5, 5) = sz * sz;
  FlightState& f = slot.flight;
  f.filter.init_state(x, P, b.t_contact_s, r);
  start_hop_fits(f);
  const ChipFilterOptions flight = flight_filter_options(c.o, c.d);
  f.filter.predict(std::max(c.step.t_s, b.t_contact_s), c.d.chip_model, flight);
  f.active = true;
  f.t_kick_s = b.t_contact_s;
  f.missed_frames = 0;
  f.seen_this_step = false;
  slot.dribbler_robot = -1;
  slot.chip_watch.clear();
  ++c.d.counters.wall_hops;
  if (observation < 0) return true;
  for (const BallSighting& s : c.step.ball_sightings) {
    if (s.joined != observation) continue;
    if (!std::isnan(s.z_m)) {
      const auto in = f.filter.innovation_point(Eigen::Vector3d(s.p_F_m.x(), s.p_F_m.y(), s.z_m),
                                                sighting_weight(c, s), flight);
      f.filter.update_point(in);
    } else {
      const Eigen::Vector3d centre = c.cameras.centre(s.camera_slot);
      if (centre.z() <= f.filter.position().z() + 0.1) continue;
      f.filter.update(centre, f.filter.innovation(s.p_F_m, centre, sighting_weight(c, s), flight));
    }
    f.seen_this_step = true;
  }
  return true;
}

bool near_flight_projection(const ChipContext& c, const BallSlot& flying, const Eigen::Vector2d& p_F_m,
                            double radius_m) {
  const Eigen::Vector3d p = flying.flight.filter.position();
  if ((p.head<2>() - p_F_m).norm() < radius_m) return true;
  const std::uint32_t active = c.cameras.active_mask(c.step.t_s);
  for (int cam = 0; cam < kMaxCameras; ++cam) {
    if (!(active >> cam & 1u)) continue;
    const Eigen::Vector3d centre = c.cameras.centre(cam);
    if (centre.z() <= p.z() + 0.1) continue;
    if ((ground_projection(p, centre, c.o.contact.ball_radius_m) - p_F_m).norm() < radius_m) return true;
  }
  return false;
}

}  // namespace vigil
