#include "vigil/ssl/world/ball_stage.h"

#include "vigil/ssl/association/assignment.h"
#include "vigil/ssl/filters/ball_motion.h"
#include "vigil/ssl/world/chip_stage.h"
#include "vigil/ssl/world/robot_stage.h"

#include <cmath>
#include <limits>

namespace vigil {
namespace {

constexpr int kMaxObservations = 32;
// Cost of explaining an observation by a kick or bounce of a hypothesis: it
// ranks after a well-predicted gated pair (cost ~2-10) and before a stale
// hypothesis whose covariance has grown past ~10 cm (cost > ~25).
constexpr double kKickCostOffset = 20.0;
// A candidate kicked further than this appears anew there (see the kick
// branch of the update); a false ball's sighting jitters by centimetres.
constexpr double kAppearsAnewBeyond_m = 0.3;

struct StepContext {
  const TrackerOptions& o;
  const CameraRegistry& cameras;
  const JoinedStep& step;
  TrackerData& d;
  BallStageScratch& s;
  ChipContext chip;
};

// Where the ball is on the field: the chip filter's while it flies.
Eigen::Vector2d slot_position(const BallSlot& slot) {
  return slot.flight.active ? Eigen::Vector2d(slot.flight.filter.position().head<2>()) : slot.filter.position();
}

void finish_rolling_fit(StepContext& c, BallSlot& slot) {
  if (!slot.rolling_fit.active()) return;
  slot.rolling_fit.stop();
  if (c.d.deceleration.add_segment(slot.rolling_fit, c.o.deceleration) && c.o.learn_deceleration &&
      c.d.deceleration.ready(c.o.deceleration)) {
    c.d.ball_model.acc_roll_m_s2 = c.d.deceleration.acc_roll_m_s2();
  }
}

// A rolling ball bounced off a wall: it hops off it in the air when fast
// enough (the chip stage follows it), else rolls back along the wall
// model's velocity, its spread added to the filter's.
void bounce_off_wall(StepContext& c, BallSlot& slot, const WallBounce& b, int observation) {
  ++c.d.counters.wall_bounces;
  // The kick that sent the ball there is over: what it published (its
  // velocity, and a hop taken for its chip) would be wrong from now on.
  if (c.d.primary >= 0 && &slot == &c.d.balls[c.d.primary]) c.d.kick.reset();
  finish_rolling_fit(c, slot);
  slot.dribbler_robot = -1;
  if (hop_off_wall(c.chip, slot, b, observation)) return;
  const WallOptions& o = c.o.walls;
  slot.filter.set_motion(position_after(b, c.step.t_s), b.v_out_m_s, 0.005,
                         std::hypot(o.restitution_sigma * b.normal_speed_m_s, 0.1));
  slot.filter.restart_slide();
  start_chip_watch(c.chip, slot);
}

// 1. predict
void predict_slot(StepContext& c, BallSlot& slot) {
  const Eigen::Vector2d p0 = slot.filter.position();
  const Eigen::Vector2d v0 = slot.filter.velocity();
  const TimeS t0 = slot.filter.time();
  slot.filter.predict(c.step.t_s, c.d.ball_model, c.o.ball_filter);
  if (slot.dribbler_robot >= 0) {
    for (std::size_t b = 0; b < c.s.bodies.size(); ++b) {
      if (c.s.body_track[b] != slot.dribbler_robot) continue;
      slot.filter.set_motion(dribbled_position(c.s.bodies[b], slot.dribble_offset_R_m),
                             dribbled_velocity(c.s.bodies[b], slot.dribble_offset_R_m), 0.0, 0.0);
      return;
    }
    slot.dribbler_robot = -1;  // its robot is gone
  }
  if (auto bounce = bounce_off_robots(p0, slot.filter.position(), v0, c.s.bodies, c.o.contact)) {
    slot.filter.set_motion(bounce->p_m, bounce->v_m_s, 0.01, 0.3);
    ++c.d.counters.bounces_predicted;
    finish_rolling_fit(c, slot);
    start_chip_watch(c.chip, slot);  // a ball that hits a robot may hop off it
  } else if (auto wall = bounce_off_walls(c.d.walls, p0, v0, t0, c.step.t_s, c.o.contact.ball_radius_m, c.o.walls)) {
    bounce_off_wall(c, slot, *wall, /*observation=*/-1);
  }
}

int find_free_slot(const TrackerData& d, double initial_score) {
  int worst = -1;
  for (int j = 0; j < kMaxBallSlots; ++j) {
    if (!d.balls[j].active) return j;
    if (j != d.primary && d.balls[j].score < initial_score &&
        (worst < 0 || d.balls[j].score < d.balls[worst].score))
      worst = j;
  }
  return worst;  // replace a weaker candidate, or -1: no room
}

// The velocity right after a kick, from where the ball was last seen and
// where it is now. The kick happened at an unknown moment since the last
// sighting: the ball moved d in at most `unseen` and at least one camera
// frame. Over a gap of lost frames d / unseen underestimates badly (the kick
// was probably late in the gap); assume a typical kick speed, bounded by
// what d allows: between d / unseen and d / frame_interval.
Eigen::Vector2d kick_velocity_guess(const StepContext& c, const BallSlot& slot, const Eigen::Vector2d& z) {
  const Eigen::Vector2d d = z - slot.p_last_seen_m;
  const double dist = d.norm();
  if (dist < 1e-9) return Eigen::Vector2d::Zero();
  double frame_s = 1.0 / 60.0;
  for (int cam = 0; cam < kMaxCameras; ++cam) {
    const double f = c.cameras.camera(cam).frame_interval_s;
    if ((c.step.camera_mask >> cam & 1u) && f > 0.0) frame_s = std::min(frame_s, f);
  }
  const double unseen = std::max(c.step.t_s - slot.t_last_seen_s, frame_s);
  const double speed = std::clamp(c.o.balls.typical_kick_speed_m_s, dist / unseen, dist / frame_s);
  return d / dist * std::min(speed, c.o.ball_filter.max_speed_m_s);
}

void record_kick(StepContext& c, const BallSlot& slot) {
  KickEvent k;
  k.p_F_m = slot.p_last_seen_m;
  k.v_F_m_s = slot.filter.velocity();
  k.t_start_s = slot.t_last_seen_s;
  double best = 0.3;  // a kicker stands within 30 cm of the ball
  for (std::size_t b = 0; b < c.s.bodies.size(); ++b) {
    const double dist = (c.s.bodies[b].p_F_m - k.p_F_m).norm();
    if (dist < best) {
      best = dist;
      const int track = c.s.body_track[b];
      k.kicker = std::make_pair(static_cast<Team>(track / kMaxRobotId), track % kMaxRobotId);
    }
  }
  c.d.kick = k;
}

void refresh_kick(StepContext& c) {
  if (!c.d.kick) return;
  KickEvent& k = *c.d.kick;
  const BallSlot* p = c.d.primary >= 0 ? &c.d.balls[c.d.primary] : nullptr;
  const BallModelStraightTwoPhase& m = c.d.ball_model;
  if (p && p->flight.active && p->flight.t_kick_s >= k.t_start_s - 0.05) {
    // A chip: its launch velocity from the chip filter, traced back; it
    // stops where its last hop ends and the roll after it does.
    const ChipFilter& f = p->flight.filter;
    if (!k.chip) {
      const double back = f.time() - k.t_start_s;
      k.v_F_m_s = f.velocity().head<2>();
      if (f.hops() == 0) k.vz_m_s = f.velocity().z() + c.o.chips.filter.gravity_m_s2 * back;
      k.chip = true;
    }
    const ChipFilter::Landing land = f.landing(c.d.chip_model, flight_filter_options(c.o, c.d));
    const BallStop stop = ball_stop(land.p_m, land.v_m_s, m, land.v_m_s.norm());
    k.p_stop_F_m = stop.p_m;
    k.t_stop_s = land.t_s + stop.t_s;
  } else {
    if (p && !k.chip && c.step.t_s - k.t_start_s < 0.15) {
      // The first frames after a kick pin its velocity down; keep the best guess.
      k.v_F_m_s = p->filter.velocity();
    }
    if (!k.chip || !p || !p->flight.active) {
      const Eigen::Vector2d from = k.chip && p ? p->filter.position() : k.p_F_m;
      const Eigen::Vector2d v = k.chip && p ? p->filter.velocity() : k.v_F_m_s;
      const BallStop stop = ball_stop(from, v, m, v.norm());
      k.p_stop_F_m = stop.p_m;
      k.t_stop_s = (k.chip && p ? c.step.t_s : k.t_start_s) + stop.t_s;
    }
  }
  if (c.step.t_s > k.t_stop_s + 0.5 || c.step.t_s - k.t_start_s > 10.0) c.d.kick.reset();
}

bool expected_and_hidden(StepContext& c, const BallSlot& slot, bool& hidden) {
  bool expected = false;
  hidden = false;
  bool all_hidden = true;
  for (int cam = 0; cam < kMaxCameras; ++cam) {
    if (!(c.step.camera_mask >> cam & 1u)) continue;
    if (!c.cameras.covers(cam, slot_position(slot), c.step.t_s)) continue;
    expected = true;
    if (!hidden_by_robot(slot_position(slot), c.cameras.centre(cam), c.s.bodies, c.o.contact)) all_hidden = false;
  }
  hidden = expected && all_hidden;
  return expected;
}

// When the ball vanished, as far as is known: when the primary p was last
// seen, or, when p itself came by a quick hand-over less than
// provisional_handover_s before its last sighting (a guess, perhaps a false
// ball seen just then), when the primary before it was.
TimeS ball_vanished_s(const TrackerData& d, const BallSlot& p, const BallHypothesesOptions& ob) {
  const bool provisional = ob.provisional_handover_s > 0 && p.t_last_seen_s - d.t_handover_s < ob.provisional_handover_s;
  return provisional ? std::min(p.t_last_seen_s, d.t_ball_vanished_s) : p.t_last_seen_s;
}

// Frames of the slowest active camera: how long "a few frames" lasts.
double frame_interval_s(const StepContext& c) {
  double frame_s = 0.0;
  const std::uint32_t active = c.cameras.active_mask(c.step.t_s);
  for (int cam = 0; cam < kMaxCameras; ++cam) {
    const double f = c.cameras.camera(cam).frame_interval_s;
    if ((active >> cam & 1u) && f > 0.0) frame_s = std::max(frame_s, f);
  }
  return frame_s > 0.0 ? frame_s : 1.0 / 60.0;
}

// A single ball appears somewhere new after the primary vanished, and
// nothing has suggested a second ball for a while: the ball was moved
// (placement, or a jump the filter could not follow). Hand over at once; in
// a field with false balls or several balls this never applies and the
// scores decide.
bool clean_handover(StepContext& c) {
  TrackerData& d = c.d;
  if (d.primary < 0 || !d.balls[d.primary].active) return false;
  if (c.step.t_s - d.t_last_rival_s <= c.o.balls.single_ball_window_s) return false;
  const BallSlot& p = d.balls[d.primary];
  const bool vanished = p.miss_streak >= 1 || c.step.t_s - p.t_last_seen_s > 0.05;
  if (p.seen_this_step || !vanished) return false;
  int fresh = -1;
  for (int j = 0; j < kMaxBallSlots; ++j) {
    const BallSlot& r = d.balls[j];
    if (j == d.primary || !r.active) continue;
    if (fresh >= 0 || r.t_appeared_s < p.t_last_seen_s) return false;  // more than one, or not new
    fresh = j;
  }
  // Seen twice: one sighting of a false ball in the frame the real ball
  // happened to be missed must not take over.
  if (fresh < 0 || !d.balls[fresh].seen_this_step || d.balls[fresh].seen_count < 2) return false;
  d.previous_primary_track = p.track_id;
  d.t_ball_vanished_s = ball_vanished_s(d, p, c.o.balls);
  d.t_handover_s = c.step.t_s;
  d.balls[fresh].score = std::max(p.score, c.o.balls.initial_score);
  d.balls[fresh].seen_count = std::max(d.balls[fresh].seen_count, c.o.balls.min_seen_to_become_primary);
  d.primary = fresh;
  ++d.counters.primary_switches;
  return true;
}

void select_primary(StepContext& c) {
  TrackerData& d = c.d;
  const BallHypothesesOptions& ob = c.o.balls;
  if (clean_handover(c)) return;
  auto eligible = [&](int j) {
    return j != d.primary && d.balls[j].active && d.balls[j].seen_count >= ob.min_seen_to_become_primary;
  };
  // The best-scored rival that passes `ok`, among those with the fewest
  // `demerits`.
  auto best_rival = [&](auto ok, auto demerits) {
    int best = -1;
    for (int j = 0; j < kMaxBallSlots; ++j) {
      const BallSlot& r = d.balls[j];
      if (!eligible(j) || !ok(r)) continue;
      if (best < 0 || demerits(r) < demerits(d.balls[best]) ||
          (demerits(r) == demerits(d.balls[best]) && r.score > d.balls[best].score))
        best = j;
    }
    return best;
  };
  const int rival = best_rival([](const BallSlot&) { return true; }, [](const BallSlot&) { return 0; });
  const bool primary_ok = d.primary >= 0 && d.balls[d.primary].active;
  if (!primary_ok) {
    int any = rival;
    if (any < 0) {  // nobody eligible yet: the best there is
      for (int j = 0; j < kMaxBallSlots; ++j)
        if (d.balls[j].active && (any < 0 || d.balls[j].score > d.balls[any].score)) any = j;
    }
    if (any != d.primary && any >= 0 && d.primary >= 0) ++d.counters.primary_switches;
    d.primary = any;
    d.t_handover_s = -std::numeric_limits<double>::infinity();
    return;
  }
  if (rival < 0) return;
  const BallSlot& p = d.balls[d.primary];
  // The ball vanished here and appeared there (moved by hand, or an
  // association lost at a kick): hand over quickly, but only to a rival that
  // appeared after the primary was last seen (a long-standing rival, e.g. a
  // static false ball beside the field, must win on score), or back to the
  // previous primary. Every rival is asked, not just the best-scored one:
  // a false ball seen a little longer must not block the ball put down.
  // - A primary hidden by a robot waits three times longer.
  // - A primary that went out of every camera's view (rolled off the field)
  //   cannot miss frames, and yet it is gone as surely: the ball put back
  //   on the field is handed over as quickly.
  // - A primary that itself came by a quick hand-over and vanished soon
  //   after was a guess, and likely a wrong one (a false ball seen just
  //   then): the ball vanished when the primary before it was last seen,
  //   and a rival that appeared since is fresh (ball_vanished_s).
  // - Out of view counts once the primary has been unseen for as long as
  //   it would take to miss `needed` frames. (A camera silent for
  //   inactive_after_s no longer covers its area: a ball there is out of
  //   view too, and a fresh rival may then take over.)
  const int needed = ob.handover_miss_streak * (p.hidden ? 3 : 1);
  const bool gone = p.miss_streak >= needed ||
                    (p.out_of_view && c.step.t_s - p.t_last_seen_s >= needed * frame_interval_s(c));
  const TimeS vanished_s = ball_vanished_s(d, p, ob);
  // Among the fresh, best first (demerits 0, 1, 2): one that appeared after
  // the primary itself was last seen; one first seen within
  // handover_overlap_s before that (cameras not synchronised); one seen
  // earlier still, while a provisional primary was seen after the ball
  // itself had vanished. The previous primary, coming back, ranks first.
  // A ball that vanished in play may come back anywhere it can have
  // rolled to since; one seen farther is another ball (a false one) until
  // the primary has been unseen for unreachable_handover_s. (Not for a
  // provisional primary: where it vanished says nothing of the ball.)
  const double unseen_s = c.step.t_s - p.t_last_seen_s;
  const bool in_play = ob.unreachable_handover_s > 0.0 && unseen_s < ob.unreachable_handover_s && !p.out_of_view &&
                       vanished_s >= p.t_last_seen_s && inside_field_lines(d.walls, p.p_last_seen_m, ob.in_play_margin_m);
  auto qualifies = [&](const BallSlot& r) {
    const bool back = r.track_id == d.previous_primary_track;
    const bool fresh = r.t_appeared_s >= vanished_s - ob.handover_overlap_s || back;
    if (in_play && !back &&
        (slot_position(r) - p.p_last_seen_m).norm() > c.o.kick_reach_m(unseen_s) + ob.unreachable_margin_m)
      return false;
    return fresh && r.seen_streak >= ob.handover_miss_streak && r.score >= ob.handover_min_score;
  };
  auto demerits = [&](const BallSlot& r) {
    if (r.track_id == d.previous_primary_track) return 0;
    return r.t_appeared_s < p.t_last_seen_s - ob.handover_overlap_s ? 2 : r.t_appeared_s < vanished_s ? 1 : 0;
  };
  const int heir = gone ? best_rival(qualifies, demerits) : -1;
  if (heir >= 0) {
    // A quick hand-over passes the old primary's score on (as
    // clean_handover does).
    d.balls[heir].score = std::max(d.balls[heir].score, p.score);
    d.t_ball_vanished_s = vanished_s;
    d.t_handover_s = c.step.t_s;
    d.previous_primary_track = p.track_id;
    d.primary = heir;
    ++d.counters.primary_switches;
  } else if (d.balls[rival].score > p.score + ob.switch_margin) {
    // Outscored: the old spot wins straight back on score while the ball
    // rests where it stopped until it is placed.
    d.t_handover_s = -std::numeric_limits<double>::infinity();
    d.previous_primary_track = p.track_id;
    d.primary = rival;
    ++d.counters.primary_switches;
  }
}

}  // namespace

void track_balls(const TrackerOptions& o, const CameraRegistry& cameras, const JoinedStep& step,
                 TrackerData& d, BallStageScratch& scratch) {
  StepContext c{o, cameras, step, d, scratch, ChipContext{o, cameras, step, d, {}, &scratch.detect_memo}};
  scratch.bodies.clear();
  scratch.body_track.clear();
  robot_bodies_at(d, step.t_s, scratch.bodies, &scratch.body_track);
  c.chip.bodies = scratch.bodies;

  for (BallSlot& slot : d.balls) {
    if (!slot.active) continue;
    slot.seen_this_step = false;
    if (predict_flight(c.chip, slot)) continue;  // in the air: the chip filter's
    predict_slot(c, slot);
  }

  // 2. associate: flying balls take their cameras' sightings first, then the
  // rolling hypotheses share the joined observations left.
  const int n_obs = std::min<int>(static_cast<int>(step.balls.size()), kMaxObservations);
  d.counters.ball_observations_dropped += step.balls.size() - n_obs;
  std::array<bool, kMaxObservations> claimed{};
  associate_flights(c.chip, std::span(claimed.data(), n_obs));
  const std::array<bool, kMaxObservations> flight_claimed = claimed;
  CandidatePairs<kMaxObservations * kMaxBallSlots> pairs;
  for (int i = 0; i < n_obs; ++i) {
    if (claimed[i]) continue;
    const JoinedBall& z = step.balls[i];
    const double w = z.weight / cameras.options().max_confidence;
    // -2 log-likelihood up to a constant: the NIS plus the log of how
    // uncertain the prediction is, so that a stale hypothesis with a huge
    // covariance does not win every observation near it.
    const double r2 = o.ball_filter.measurement_sigma_m * o.ball_filter.measurement_sigma_m / w;
    auto cost = [r2](const kalman::Innovation<2>& in) { return in.nis + std::log(in.S.determinant() / (r2 * r2)); };
    for (int j = 0; j < kMaxBallSlots; ++j) {
      const BallSlot& slot = d.balls[j];
      if (!slot.active || slot.flight.active) continue;
      const auto in = slot.filter.innovation(z.p_F_m, w, o.ball_filter);
      if (in.nis < o.balls.gate_chi2) {
        pairs.add(i, j, cost(in));
        continue;
      }
      // Outside the gate but inside the gate widened for a manoeuvre: the
      // rolling ball was pushed off its line by more than the model allows
      // (a wrong slide-to-roll switch, a curve, a noise spike against a
      // tight prediction), which the filter's manoeuvre re-update follows.
      // Declared a kick instead, its velocity would restart from a guess.
      // A ball at rest has no line to leave: a sighting off it is a kick.
      if (o.balls.manoeuvre_gate && in.nis > o.ball_filter.manoeuvre_nis &&
          slot.filter.velocity().norm() > o.balls.manoeuvre_gate_min_speed_m_s) {
        if (const auto wide = slot.filter.manoeuvre_innovation(z.p_F_m, w, o.ball_filter);
            wide && wide->nis < o.balls.gate_chi2) {
          pairs.add(i, j, cost(*wide), /*kick=*/false, /*manoeuvre=*/true);
          continue;
        }
      }
      // A candidate (not the primary, which may be young after a start or
      // a loss) seen too rarely to be a ball yet (a false ball's
      // sighting) has no motion to be kicked out of: a sighting far from it
      // is a new candidate, not this one moved. (Else a false ball seen
      // once took the sightings of a ball put down 2 m away, and, older
      // than the primary's vanishing, it was no fresh rival to hand over to.)
      if (j != d.primary && slot.seen_count < o.balls.min_seen_to_become_primary) continue;
      const double unseen = step.t_s - slot.t_last_seen_s;
      const double reach = o.kick_reach_m(unseen);
      const double dist = (z.p_F_m - slot.p_last_seen_m).norm();
      if (dist < reach) pairs.add(i, j, kKickCostOffset + dist / reach, /*kick=*/true);
    }
  }

  // 3. update
  pairs.assign_greedy([&](const Pair& p) {
    const JoinedBall& z = step.balls[p.observation];
    const double w = z.weight / cameras.options().max_confidence;
    BallSlot& slot = d.balls[p.track];
    claimed[p.observation] = true;
    // Outside the gate, short of where it would have rolled, at the
    // farthest place balls have reached towards a wall not yet known: it
    // came back off that wall, which now is known.
    std::optional<WallBounce> wall;
    // (Not a ball that a robot stopped there.)
    if (p.kick && !slot.flight.active && !touching_robot(z.p_F_m, scratch.bodies, o.contact, 0.05)) {
      std::optional<Eigen::Vector3d> camera;
      for (const BallSighting& s : step.ball_sightings)
        if (s.joined == p.observation) camera = cameras.centre(s.camera_slot);
      wall = bounce_off_frontier(d.walls, slot.p_last_seen_m, slot.filter.velocity(), slot.t_last_seen_s, z.p_F_m,
                                 step.t_s, o.contact.ball_radius_m, camera, o.walls);
    }
    if (wall) {
      confirm_wall(d.walls, wall->wall, wall->p_contact_m, o.contact.ball_radius_m);
      bounce_off_wall(c, slot, *wall, p.observation);
      slot.seen_this_step = true;
      if (slot.flight.active) return;
      slot.filter.update(slot.filter.innovation(z.p_F_m, w, o.ball_filter), o.ball_filter);
      watch_for_chip(c.chip, slot, p.observation);
      return;
    }
    if (p.kick) {
      const Eigen::Vector2d v_guess = kick_velocity_guess(c, slot, z.p_F_m);
      slot.filter.restart_velocity(v_guess, o.ball_filter);
      // A kick first seen after its slide would be over (frames were lost):
      // the ball rolls already. Without this the filter slides it at
      // acc_slide down to k_switch of a speed it no longer has.
      const double s_guess = v_guess.norm();
      if (s_guess > 1e-6) {
        const BallModelStraightTwoPhase& m = d.ball_model;
        const double k = std::max(m.k_switch, 1e-3);
        const double slide_s = (s_guess / k) * (1.0 - k) / std::max(-m.acc_slide_m_s2, 1e-3);
        if ((z.p_F_m - slot.p_last_seen_m).norm() / s_guess > slide_s) slot.filter.assume_rolling(m);
      }
      slot.dribbler_robot = -1;
      finish_rolling_fit(c, slot);
      // A candidate seen somewhere new (the ball put down near an old
      // candidate's last place) appears there now, as a new one would:
      // the hand-over's freshness is about when it was first seen here.
      // (Not a false ball's sighting jittering just outside its gate.)
      if (p.track != d.primary && (z.p_F_m - slot.p_last_seen_m).norm() > kAppearsAnewBeyond_m)
        slot.t_appeared_s = step.t_s;
      ++d.counters.kicks;
      slot.filter.update(slot.filter.innovation(z.p_F_m, w, o.ball_filter), o.ball_filter);
      if (p.track == d.primary) {
        record_kick(c, slot);
        start_kick_watch(c.chip, slot);
      }
      start_chip_watch(c.chip, slot);  // the new motion may be a chip
    } else {
      slot.filter.update(slot.filter.innovation(z.p_F_m, w, o.ball_filter), o.ball_filter);
      // The new motion may be a chip seen projected (a chip off a rolling
      // ball leaves its line as little as a manoeuvre at first).
      if (p.manoeuvre) start_chip_watch(c.chip, slot);
    }
    slot.seen_this_step = true;
    watch_for_chip(c.chip, slot, p.observation);
    if (slot.flight.active) {  // it took off
      finish_rolling_fit(c, slot);
      return;
    }
    // Feed the deceleration fit with the raw measurement while rolling freely.
    const double speed = slot.filter.velocity().norm();
    const bool rolling = speed <= d.ball_model.k_switch * slot.filter.kick_speed() + 1e-9 &&
                         slot.dribbler_robot < 0;
    if (rolling && speed > o.deceleration.min_speed_m_s) {
      if (!slot.rolling_fit.active()) slot.rolling_fit.start(slot.filter.position(), slot.filter.velocity(), step.t_s);
      slot.rolling_fit.add(z.p_F_m, step.t_s);
    } else {
      finish_rolling_fit(c, slot);
    }
  });

  // Evidence of other balls: an observation the primary did not claim while
  // the primary itself is seen. With cameras that are not synchronised the
  // primary may be seen by another camera a few ms later; such an
  // observation only counts once the primary has been seen again (had the
  // primary vanished instead, the observation may be the ball itself, moved).
  const bool have_primary = d.primary >= 0 && d.balls[d.primary].active;
  const bool primary_seen = have_primary && d.balls[d.primary].seen_this_step;
  if (have_primary) {
    const BallSlot& p = d.balls[d.primary];
    if (primary_seen) {
      if (n_obs > 1) d.t_last_rival_s = step.t_s;
      if (d.t_rival_unconfirmed_s > -1e300) d.t_last_rival_s = std::max(d.t_last_rival_s, d.t_rival_unconfirmed_s);
      d.t_rival_unconfirmed_s = -std::numeric_limits<double>::infinity();
    } else if (n_obs > 0 && p.miss_streak == 0 && step.t_s - p.t_last_seen_s < 0.1) {
      d.t_rival_unconfirmed_s = step.t_s;
    }
  }

  // 4. spawn
  for (int i = 0; i < n_obs; ++i) {
    if (claimed[i]) continue;
    const int j = find_free_slot(d, o.balls.initial_score);
    if (j < 0) {
      ++d.counters.ball_observations_dropped;
      continue;
    }
    if (j == d.primary) d.primary = -1;
    BallSlot& slot = d.balls[j];
    slot = BallSlot{};
    slot.active = true;
    slot.track_id = d.next_ball_track_id++;
    slot.filter.init(step.balls[i].p_F_m, step.t_s, o.ball_filter);
    slot.score = o.balls.initial_score;  // seen_count 0: scoring below does not raise it yet
    slot.visibility = 0.5;               // one sighting: detection rate unknown
    slot.t_appeared_s = step.t_s;
    slot.seen_this_step = true;
    ++d.counters.ball_tracks_created;
    start_chip_watch(c.chip, slot);
    watch_for_chip(c.chip, slot, i);
  }

  // 5. score
  for (BallSlot& slot : d.balls) {
    if (!slot.active) continue;
    if (slot.seen_this_step) {
      if (slot.seen_count > 0) slot.score += o.balls.seen_gain * (1.0 - slot.score);
      ++slot.seen_count;
      ++slot.seen_streak;
      slot.miss_streak = 0;
      slot.t_last_seen_s = step.t_s;
      slot.p_last_seen_m = slot_position(slot);
      // Only the primary teaches where the walls stand: false balls beside
      // the field do not.
      if (o.walls.enabled && &slot == &d.balls[std::max(d.primary, 0)] && d.primary >= 0 && !slot.flight.active)
        note_ball_seen(d.walls, slot.p_last_seen_m, o.contact.ball_radius_m);
      slot.visibility += 0.3 * (1.0 - slot.visibility);
      slot.hidden = false;
      slot.out_of_view = false;
      if (!slot.flight.active && (slot.dribbler_robot < 0 || slot.filter.velocity().norm() > 0.05)) {
        const auto dribble = find_dribbler_contact(slot.filter.position(), slot.filter.velocity(), scratch.bodies, o.contact);
        slot.dribbler_robot = dribble ? scratch.body_track[dribble->robot] : -1;
        if (dribble) slot.dribble_offset_R_m = dribble->offset_R_m;
      }
    } else {
      bool hidden = false;
      if (expected_and_hidden(c, slot, hidden)) {
        // A miss is evidence against the ball only as far as the ball is
        // usually seen: with detections lost 90 % of the time (visibility
        // ~0.1) a miss says little, for a ball seen every frame it says a
        // lot. (The penalty approximates -log(1 - p_detect), p_detect being
        // the running visibility.)
        const double surprise = std::clamp(2.0 * slot.visibility, 0.1, 2.0);
        slot.score -= o.balls.miss_penalty * surprise * (hidden ? o.balls.hidden_penalty_factor : 1.0);
        slot.visibility -= 0.3 * slot.visibility;
        slot.seen_streak = 0;
        ++slot.miss_streak;
        slot.out_of_view = false;
      } else if (!c.cameras.covered_by_any(slot_position(slot), step.t_s)) {
        // Out of every camera's view (off the field): nobody can confirm it,
        // so it fades slowly and a ball seen on the field can win.
        slot.score -= o.balls.miss_penalty * o.balls.out_of_view_penalty_factor;
        slot.out_of_view = true;
      }
      slot.hidden = hidden;
      const bool primary = &slot == &d.balls[std::max(d.primary, 0)] && d.primary >= 0;
      const double limit = !primary ? o.balls.candidate_max_unseen_s
                                    : o.balls.max_unseen_s * (hidden || slot.dribbler_robot >= 0 ? 2.0 : 1.0);
      if (slot.score <= 0.0 || step.t_s - slot.t_last_seen_s > limit) slot.active = false;
    }
  }

  watch_kick(c.chip, std::span(flight_claimed.data(), n_obs));

  // 6. merge hypotheses that describe one ball (e.g. after a kick that
  // spawned a second one): the stronger keeps it.
  for (int a = 0; a < kMaxBallSlots; ++a) {
    for (int b = a + 1; b < kMaxBallSlots; ++b) {
      BallSlot& A = d.balls[a];
      BallSlot& B = d.balls[b];
      if (!A.active || !B.active) continue;
      if (A.flight.active || B.flight.active) {
        // A hypothesis started on one camera's view of a flying ball before
        // the chip was recognised is the flying ball.
        if (A.flight.active && B.flight.active) continue;
        BallSlot& flying = A.flight.active ? A : B;
        BallSlot& other = A.flight.active ? B : A;
        if (!near_flight_projection(c.chip, flying, other.filter.position(), 0.1)) continue;
        flying.score = std::max(flying.score, other.score);
        flying.seen_count = std::max(flying.seen_count, other.seen_count);
        // The same ball: a hand-over's bookkeeping (t_handover_s) stays.
        if (&other == &d.balls[std::max(d.primary, 0)] && d.primary >= 0) d.primary = static_cast<int>(&flying - d.balls.data());
        other.active = false;
        continue;
      }
      if ((A.filter.position() - B.filter.position()).norm() > o.balls.merge_distance_m) continue;
      if ((A.filter.velocity() - B.filter.velocity()).norm() > 0.5) continue;
      const bool keep_a = a == d.primary || (b != d.primary && A.score >= B.score);
      BallSlot& loser = keep_a ? B : A;
      BallSlot& winner = keep_a ? A : B;
      winner.score = std::max(winner.score, loser.score);
      winner.seen_count = std::max(winner.seen_count, loser.seen_count);
      loser.active = false;
    }
  }
  if (d.primary >= 0 && !d.balls[d.primary].active) d.primary = -1;

  // 7. select
  select_primary(c);
  refresh_kick(c);
}

}  // namespace vigil
