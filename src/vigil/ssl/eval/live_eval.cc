#include "vigil/ssl/eval/live_eval.h"

#include "vigil/ssl/pipeline/clock_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vigil {
namespace {

/// Times of the truth rows that follow a placement jump.
std::vector<double> placement_times(const GroundTruth& truth, const LiveEvalOptions& o) {
  std::vector<double> out;
  for (std::size_t i = 1; i < truth.balls.size(); ++i)
    if ((truth.balls[i].p_m - truth.balls[i - 1].p_m).norm() > o.placement_jump_m) out.push_back(truth.balls[i].t_s);
  return out;
}

bool just_after(const std::vector<double>& times, double t, double grace_s) {
  auto it = std::upper_bound(times.begin(), times.end(), t);
  return it != times.begin() && t - *std::prev(it) <= grace_s;
}

double angle_between(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b));
}

constexpr double kOracleBucketS = 0.05, kOracleHalfWindowS = 3.0, kOracleTouchS = 0.5;

}  // namespace

OracleClock::OracleClock(const std::vector<SentPacket>& sent) {
  for (const SentPacket& p : sent) {
    const double o = p.send_s - p.t_capture_s;
    if (!std::isfinite(o)) continue;
    if (!points_.empty() &&
        std::floor(points_.back().receive_s / kOracleBucketS) == std::floor(p.send_s / kOracleBucketS)) {
      if (o < points_.back().offset_s) points_.back() = {p.send_s, o};
    } else {
      points_.push_back({p.send_s, o});
    }
  }
  options_.min_span_s = 0.5;
}

double OracleClock::at(double r) {
  auto lo = std::lower_bound(points_.begin(), points_.end(), r - kOracleHalfWindowS,
                             [](const ClockPoint& p, double x) { return p.receive_s < x; });
  auto hi = std::upper_bound(points_.begin(), points_.end(), r + kOracleHalfWindowS,
                             [](double x, const ClockPoint& p) { return x < p.receive_s; });
  if (lo == hi) return r - (lo == points_.end() ? points_.back() : *lo).offset_s;
  const ClockLine line =
      fit_lower_envelope(std::span<const ClockPoint>(&*lo, static_cast<std::size_t>(hi - lo)), options_, hull_);
  // The line is below every point of the window; where the source's clock
  // stalled inside it, it is below the points near r too: lifted to touch
  // the lowest of them, it follows the stall on both sides.
  double lift = std::numeric_limits<double>::infinity();
  for (auto it = lo; it != hi; ++it)
    if (std::abs(it->receive_s - r) <= kOracleTouchS) lift = std::min(lift, it->offset_s - line.at(it->receive_s));
  return r - line.at(r) - (std::isfinite(lift) ? lift : 0.0);
}

double OracleClock::drift() { return points_.size() < 2 ? 0.0 : fit_lower_envelope(points_, options_, hull_).drift; }

KickLags score_kicks(const GroundTruth& truth, const std::vector<SentPacket>& sent,
                     const std::vector<PublishedFrame>& frames, const LiveEvalOptions& o) {
  KickLags k;
  const std::vector<double> placements = placement_times(truth, o);
  std::vector<double> lag_frames, lag_s;
  const auto& rows = truth.balls;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double dv = rows[i].v_m_s.head<2>().norm() - rows[i - 1].v_m_s.head<2>().norm();
    if (dv < o.kick_dv_m_s || (rows[i].p_m - rows[i - 1].p_m).norm() > o.placement_jump_m) continue;
    if (just_after(placements, rows[i].t_s, o.placement_grace_s)) continue;
    // The kick happened between the rows; a packet captured at the later
    // row or after it surely sees it (cameras need not capture at the
    // rows' times; grSim's do).
    auto sighting = std::find_if(sent.begin(), sent.end(),
                                 [&](const SentPacket& p) { return p.t_capture_s >= rows[i].t_s - 1e-6; });
    if (sighting == sent.end()) continue;
    ++k.kicks;
    k.sightings.emplace_back(rows[i - 1].t_s, sighting->send_s);
    auto f = std::find_if(frames.begin(), frames.end(),
                          [&](const PublishedFrame& pf) { return pf.receive_s > sighting->send_s; });
    bool shown = false;
    for (auto first = f; f != frames.end() && f->receive_s - sighting->send_s <= o.kick_window_s; ++f) {
      const auto bt = truth_ball_at(truth, f->t_s, o);
      if (!f->has_ball || !bt) continue;
      const Eigen::Vector2d vt = bt->v_m_s.head<2>(), vp = f->ball_v_m_s.head<2>();
      if (vp.norm() >= o.kick_speed_share * vt.norm() && angle_between(vp, vt) <= o.kick_angle_rad) {
        lag_frames.push_back(static_cast<double>(f - first));
        lag_s.push_back(f->receive_s - sighting->send_s);
        shown = true;
        break;
      }
    }
    if (!shown) ++k.never_shown;
  }
  k.frames = error_stats(std::move(lag_frames));
  k.s = error_stats(std::move(lag_s));
  return k;
}

std::optional<BallTruth> truth_ball_at(const GroundTruth& truth, double t, const LiveEvalOptions& o) {
  const auto& rows = truth.balls;
  auto it = std::upper_bound(rows.begin(), rows.end(), t, [](double x, const BallTruth& b) { return x < b.t_s; });
  if (it == rows.begin() || it == rows.end()) {
    if (it != rows.begin() && std::abs(std::prev(it)->t_s - t) < 1e-9) return *std::prev(it);
    return std::nullopt;
  }
  const BallTruth& a = *std::prev(it);
  const BallTruth& b = *it;
  const double dt = b.t_s - a.t_s;
  if (dt > o.max_truth_gap_s || (b.p_m - a.p_m).norm() > o.placement_jump_m) return std::nullopt;
  const double u = dt > 0 ? (t - a.t_s) / dt : 0.0;
  BallTruth out = a;
  out.t_s = t;
  out.p_m = a.p_m + u * (b.p_m - a.p_m);
  out.v_m_s = a.v_m_s + u * (b.v_m_s - a.v_m_s);
  return out;
}

BallErrors score_ball_errors(const GroundTruth& truth, const std::vector<PublishedFrame>& frames,
                             const LiveEvalOptions& o) {
  const std::vector<double> placements = placement_times(truth, o);
  std::vector<double> all, physical;
  BallErrors out;
  for (const PublishedFrame& f : frames) {
    const auto bt = truth_ball_at(truth, f.t_s, o);
    if (!bt) continue;
    ++out.scored;
    if (!f.has_ball) {
      ++out.no_ball;
      out.series.emplace_back(f.t_s, NAN);
      continue;
    }
    // In the field plane, as `vigil eval` scores replay.
    const double e = (f.ball_p_m.head<2>() - bt->p_m.head<2>()).norm();
    out.series.emplace_back(f.t_s, e);
    all.push_back(e);
    if (!just_after(placements, f.t_s, o.placement_grace_s)) physical.push_back(e);
  }
  out.all_m = error_stats(std::move(all));
  out.physical_m = error_stats(std::move(physical));
  return out;
}

LiveEvalReport score_live(const GroundTruth& truth, const std::vector<SentPacket>& sent,
                          const std::vector<PublishedFrame>& frames, const LiveEvalOptions& o) {
  LiveEvalReport r;
  r.frames = frames.size();
  const BallErrors balls = score_ball_errors(truth, frames, o);
  r.frames_scored = balls.scored;
  r.frames_no_ball = balls.no_ball;
  r.ball_m = balls.all_m;
  r.ball_physical_m = balls.physical_m;
  r.ball_series = balls.series;

  for (std::size_t i = 1; i < frames.size(); ++i)
    if (!(frames[i].t_s > frames[i - 1].t_s)) {
      ++r.timestamps_not_increasing;
      r.largest_step_back_s = std::max(r.largest_step_back_s, frames[i - 1].t_s - frames[i].t_s);
    }

  // How far each frame was predicted past the newest data sent before it,
  // and how far the oracle clock says it should have been.
  OracleClock oracle(sent);
  if (!oracle.empty()) {
    r.oracle_drift = oracle.drift();
    std::vector<double> clock_error, horizon, true_horizon;
    std::size_t next = 0;
    double newest = -INFINITY;
    for (const PublishedFrame& f : frames) {
      while (next < sent.size() && sent[next].send_s <= f.receive_s) newest = std::max(newest, sent[next++].t_capture_s);
      if (!std::isfinite(newest)) continue;
      const double now = oracle.at(f.receive_s);
      clock_error.push_back(std::abs(f.t_s - now));
      horizon.push_back(f.t_s - newest);
      true_horizon.push_back(now - newest);
    }
    r.clock_error_s = error_stats(std::move(clock_error));
    r.horizon_s = error_stats(std::move(horizon));
    r.true_horizon_s = error_stats(std::move(true_horizon));
  }

  r.kicks = score_kicks(truth, sent, frames, o);
  std::vector<double> observable;
  const std::vector<double> placements = placement_times(truth, o);
  for (const PublishedFrame& f : frames) {
    const bool unseen_kick = std::any_of(r.kicks.sightings.begin(), r.kicks.sightings.end(), [&](const auto& k) {
      return f.t_s >= k.first && f.receive_s <= k.second;
    });
    if (unseen_kick) ++r.frames_before_sighting;
    const auto bt = truth_ball_at(truth, f.t_s, o);
    if (unseen_kick || !bt || !f.has_ball || just_after(placements, f.t_s, o.placement_grace_s)) continue;
    observable.push_back((f.ball_p_m.head<2>() - bt->p_m.head<2>()).norm());
  }
  r.ball_observable_m = error_stats(std::move(observable));
  return r;
}

}  // namespace vigil
