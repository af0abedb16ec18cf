#include "vigil/ssl/world/tracker_options.h"

#include <cmath>

#include <fmt/format.h>

#include <algorithm>

namespace vigil {

bool TrackerOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* name, double value, const char* rule) {
    if (error) *error = fmt::format("tracker option {} = {} is invalid: {}", name, value, rule);
    return false;
  };
  if (!(ball_filter.measurement_sigma_m > 0)) return fail("ball_filter.measurement_sigma_m", ball_filter.measurement_sigma_m, "must be > 0");
  if (!(ball_filter.accel_sigma_m_s2 > 0)) return fail("ball_filter.accel_sigma_m_s2", ball_filter.accel_sigma_m_s2, "must be > 0");
  if (!(balls.manoeuvre_gate_min_speed_m_s >= 0 && std::isfinite(balls.manoeuvre_gate_min_speed_m_s))) return fail("balls.manoeuvre_gate_min_speed_m_s", balls.manoeuvre_gate_min_speed_m_s, "must be finite and >= 0");
  if (!(ball_filter.gap_accel_sigma_m_s2 >= 0 && std::isfinite(ball_filter.gap_accel_sigma_m_s2))) return fail("ball_filter.gap_accel_sigma_m_s2", ball_filter.gap_accel_sigma_m_s2, "must be finite and >= 0");
  if (!(ball_filter.gap_min_s >= 0 && std::isfinite(ball_filter.gap_min_s))) return fail("ball_filter.gap_min_s", ball_filter.gap_min_s, "must be finite and >= 0");
  if (!(ball_filter.manoeuvre_nis >= 0)) return fail("ball_filter.manoeuvre_nis", ball_filter.manoeuvre_nis, "must be >= 0 (0: off)");
  if (!(ball_filter.manoeuvre_accel_sigma_m_s2 >= 0)) return fail("ball_filter.manoeuvre_accel_sigma_m_s2", ball_filter.manoeuvre_accel_sigma_m_s2, "must be >= 0");
  if (!(ball_filter.manoeuvre_max_gap_s >= 0)) return fail("ball_filter.manoeuvre_max_gap_s", ball_filter.manoeuvre_max_gap_s, "must be >= 0 s");
  if (!(robot_filter.position_sigma_m > 0)) return fail("robot_filter.position_sigma_m", robot_filter.position_sigma_m, "must be > 0");
  if (!(balls.initial_score > 0 && balls.initial_score < 1)) return fail("balls.initial_score", balls.initial_score, "must be in (0, 1)");
  if (!(balls.seen_gain > 0 && balls.seen_gain <= 1)) return fail("balls.seen_gain", balls.seen_gain, "must be in (0, 1]");
  if (!(balls.miss_penalty > 0 && balls.miss_penalty < 1)) return fail("balls.miss_penalty", balls.miss_penalty, "must be in (0, 1)");
  if (!(balls.gate_chi2 > 0)) return fail("balls.gate_chi2", balls.gate_chi2, "must be > 0");
  if (!(balls.provisional_handover_s >= 0 && balls.provisional_handover_s <= 10))
    return fail("balls.provisional_handover_s", balls.provisional_handover_s, "must be in [0, 10] s (0: off)");
  if (!(balls.unreachable_handover_s >= 0 && balls.unreachable_handover_s <= 10))
    return fail("balls.unreachable_handover_s", balls.unreachable_handover_s, "must be in [0, 10] s (0: off)");
  if (!(balls.in_play_margin_m >= 0 && std::isfinite(balls.in_play_margin_m))) return fail("balls.in_play_margin_m", balls.in_play_margin_m, "must be finite and >= 0");
  if (!(balls.unreachable_margin_m >= 0 && std::isfinite(balls.unreachable_margin_m))) return fail("balls.unreachable_margin_m", balls.unreachable_margin_m, "must be finite and >= 0");
  if (!(balls.handover_overlap_s >= 0 && balls.handover_overlap_s <= 1))
    return fail("balls.handover_overlap_s", balls.handover_overlap_s, "must be in [0, 1] s");
  if (!(chips.learn_slide_max_sigma_m_s2 > 0)) return fail("chips.learn_slide_max_sigma_m_s2", chips.learn_slide_max_sigma_m_s2, "must be > 0 m/s^2");
  if (!(chips.soft_min_sightings >= 3)) return fail("chips.soft_min_sightings", chips.soft_min_sightings, "must be >= 3 (the parabola's launch speeds)");
  if (!(chips.filter.measurement_sigma_m > 0)) return fail("chips.filter.measurement_sigma_m", chips.filter.measurement_sigma_m, "must be > 0 m");
  if (!(chips.filter.point_sigma_m > 0)) return fail("chips.filter.point_sigma_m", chips.filter.point_sigma_m, "must be > 0 m");
  if (!(chips.kick_lookback_s >= 0 && chips.kick_lookback_s <= 0.5)) return fail("chips.kick_lookback_s", chips.kick_lookback_s, "must be in [0, 0.5] s");
  if (!(chips.refit.radius_m > 0 && chips.refit.radius_m <= 2.0)) return fail("chips.refit.radius_m", chips.refit.radius_m, "must be in (0, 2] m");
  if (chips.refit.min_hop_sightings < 3 || chips.refit.min_hop_sightings > 64)
    return fail("chips.refit.min_hop_sightings", chips.refit.min_hop_sightings, "must be in [3, 64]");
  if (!(chips.filter.horizontal_decel_m_s2 >= 0)) return fail("chips.filter.horizontal_decel_m_s2", chips.filter.horizontal_decel_m_s2, "must be >= 0 m/s^2");
  if (!(walls.restitution >= 0 && walls.restitution <= 1)) return fail("walls.restitution", walls.restitution, "must be in [0, 1]");
  if (!(walls.tangential_keep >= 0 && walls.tangential_keep <= 1)) return fail("walls.tangential_keep", walls.tangential_keep, "must be in [0, 1]");
  if (!(walls.hop_per_speed >= 0 && walls.hop_per_speed <= 2)) return fail("walls.hop_per_speed", walls.hop_per_speed, "must be in [0, 2]");
  if (!(walls.restitution_sigma > 0 && walls.tangential_keep_sigma > 0 && walls.hop_sigma > 0))
    return fail("walls.*_sigma", std::min({walls.restitution_sigma, walls.tangential_keep_sigma, walls.hop_sigma}), "must be > 0");
  if (!(walls.min_hop_height_m >= 0)) return fail("walls.min_hop_height_m", walls.min_hop_height_m, "must be >= 0 m");
  if (!(walls.min_normal_speed_m_s > 0)) return fail("walls.min_normal_speed_m_s", walls.min_normal_speed_m_s, "must be > 0 m/s");
  if (!(walls.min_shortfall_m > 0)) return fail("walls.min_shortfall_m", walls.min_shortfall_m, "must be > 0 m");
  if (!(walls.frontier_reach_m > 0)) return fail("walls.frontier_reach_m", walls.frontier_reach_m, "must be > 0 m");
  if (!(history_s >= 0 && history_s <= 2)) return fail("history_s", history_s, "must be in [0, 2] s");
  if (!(same_instant_tolerance_s >= 0 && same_instant_tolerance_s < 0.01)) return fail("same_instant_tolerance_s", same_instant_tolerance_s, "must be in [0, 0.01) s");
  if (!(max_time_jump_s > history_s)) return fail("max_time_jump_s", max_time_jump_s, "must exceed history_s");
  return true;
}

}  // namespace vigil
