#include "vigil/ssl/eval/lost_frames.h"

#include "vigil/ssl/world/tracker.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>

namespace vigil {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


std::string num(double x) { return std::isfinite(x) ? fmt::format("{:.9g}", x) : std::string("nan"); }

}  // namespace

std::vector<double> LostFramesOptions::default_shares() {
  std::vector<double> s;
  for (int k = 0; k <= 19; ++k) s.push_back(k * 0.05);
  return s;
}

const char* method_name(LostFramesMethod m) {
  switch (m) {
    case LostFramesMethod::kVigil: return "vigil";
    case LostFramesMethod::kHoldLast: return "hold_last";
    case LostFramesMethod::kFloor: return "floor";
    case LostFramesMethod::kFloorNoisy: return "floor_noisy";
  }
  return "?";
}

struct LostFramesExperiment::Workspace {
  std::vector<VisionInput> inputs;  // a copy whose deleted frames lose their balls
  std::vector<Eigen::Vector2d> est;
  std::vector<char> has, is_deleted;
};

LostFramesExperiment::LostFramesExperiment(const VisionInputs& inputs, const GroundTruth& truth,
                                           TrackerOptions tracker_options, LostFramesOptions options)
    : inputs_(inputs.inputs), truth_(truth), tracker_options_(std::move(tracker_options)), options_(std::move(options)) {
  if (options_.runs < 1) throw std::invalid_argument("lost frames: runs must be at least 1");
  if (options_.shares.empty()) throw std::invalid_argument("lost frames: no shares");
  for (double p : options_.shares)
    if (!(p >= 0.0 && p <= 1.0)) throw std::invalid_argument(fmt::format("lost frames: share {} is not in [0, 1]", p));
  if (!(options_.match_tolerance_s >= 0.0)) throw std::invalid_argument("lost frames: match tolerance must be >= 0");
  if (!(options_.skip_after_placement_s >= 0.0))
    throw std::invalid_argument("lost frames: skip_after_placement_s must be >= 0");
  if (!(options_.within_m > 0.0)) throw std::invalid_argument("lost frames: within distance must be > 0");
  if (options_.threads < 0) throw std::invalid_argument("lost frames: threads must be >= 0");
  if (!(options_.floor_event_dv_m_s > 0.0 && std::isfinite(options_.floor_event_dv_m_s)))
    throw std::invalid_argument(
        fmt::format("lost frames: floor_event_dv_m_s must be > 0 and finite, not {}", options_.floor_event_dv_m_s));
  if (!(options_.floor_wall_margin_m >= 0.0 && std::isfinite(options_.floor_wall_margin_m)))
    throw std::invalid_argument(
        fmt::format("lost frames: floor_wall_margin_m must be >= 0 and finite, not {}", options_.floor_wall_margin_m));

  // Each detection packet belongs to the truth row nearest its t_capture.
  std::vector<long> frame_of_truth(truth_.balls.size(), -1);
  std::vector<long> truth_of_packet;
  for (const VisionInput& in : inputs_) {
    if (!in.frame) continue;
    ++camera_frames_;
    const double t = in.frame->t_capture_s;
    const auto it = std::lower_bound(truth_.balls.begin(), truth_.balls.end(), t,
                                     [](const BallTruth& b, double x) { return b.t_s < x; });
    long best = -1;
    double best_dt = options_.match_tolerance_s;
    if (it != truth_.balls.end() && std::abs(it->t_s - t) <= best_dt) {
      best = static_cast<long>(it - truth_.balls.begin());
      best_dt = std::abs(it->t_s - t);
    }
    if (it != truth_.balls.begin() && std::abs(std::prev(it)->t_s - t) <= best_dt)
      best = static_cast<long>(std::prev(it) - truth_.balls.begin());
    truth_of_packet.push_back(best);
    if (best < 0) ++unmatched_;
    else frame_of_truth[static_cast<std::size_t>(best)] = 0;  // marked; numbered below
  }
  for (std::size_t k = 0; k < frame_of_truth.size(); ++k) {
    if (frame_of_truth[k] < 0) continue;
    frame_of_truth[k] = static_cast<long>(frames_.size());
    Frame f;
    f.t_s = truth_.balls[k].t_s;
    f.truth_index = k;
    frames_.push_back(std::move(f));
  }
  if (frames_.empty())
    throw std::invalid_argument(fmt::format(
        "lost frames: none of the {} detection packets is within {} s of a ball truth row (is the truth for this "
        "capture?)",
        camera_frames_, options_.match_tolerance_s));
  std::size_t packet = 0;
  for (std::size_t i = 0; i < inputs_.size(); ++i) {
    if (!inputs_[i].frame) continue;
    const long tk = truth_of_packet[packet++];
    const long fi = tk < 0 ? -1 : frame_of_truth[static_cast<std::size_t>(tk)];
    frame_of_packet_.push_back(fi);
    if (fi < 0 || inputs_[i].frame->balls.empty()) continue;
    Frame& f = frames_[static_cast<std::size_t>(fi)];
    f.inputs.push_back(i);
    const Eigen::Vector2d truth_m = truth_.balls[f.truth_index].p_m.head<2>();
    for (const BallDetection& b : inputs_[i].frame->balls)
      if ((b.p_F_m - truth_m).norm() <= kNoisyFloorGate_m) f.noise_m.push_back(b.p_F_m - truth_m);
  }
  for (const Frame& f : frames_) frames_with_ball_ += f.inputs.empty() ? 0 : 1;
  // Placements: truth jumps; the frames shortly after them are not scored.
  std::vector<double> jumps;
  for (std::size_t k = 1; k < truth_.balls.size(); ++k)
    if ((truth_.balls[k].p_m - truth_.balls[k - 1].p_m).head<2>().norm() > options_.placement_jump_m)
      jumps.push_back(truth_.balls[k].t_s);
  placements_ = jumps.size();
  for (Frame& f : frames_) {
    if (options_.skip_after_placement_s > 0)
      for (double tj : jumps)
        if (f.t_s >= tj - 1e-9 && f.t_s - tj <= options_.skip_after_placement_s) f.scored = false;
    scored_frames_ += f.scored ? 1 : 0;
  }
  // The floor's walls: where the inputs' first geometry says they stand.
  FieldGeometry geometry;
  for (const VisionInput& in : inputs_)
    if (in.geometry) {
      geometry = *in.geometry;
      floor_geometry_ = true;
      break;
    }
  find_floor_events(geometry);
  Tracker check(tracker_options_);  // throws on bad options now, not in a worker thread
}

void LostFramesExperiment::find_floor_events(const FieldGeometry& g) {
  const double wall_x_m = g.field_length_m / 2 + g.boundary_width_m;
  const double wall_y_m = g.field_width_m / 2 + g.boundary_width_m;
  // Distance to the nearest wall, negative beyond it (grSim's real wall
  // stands further out than the published one).
  auto to_wall = [&](const Eigen::Vector3d& p) {
    return std::min(wall_x_m - std::abs(p.x()), wall_y_m - std::abs(p.y()));
  };
  for (std::size_t k = 1; k < frames_.size(); ++k) {
    const BallTruth& a = truth_.balls[frames_[k - 1].truth_index];
    const BallTruth& b = truth_.balls[frames_[k].truth_index];
    if ((b.p_m - a.p_m).head<2>().norm() > options_.placement_jump_m) {
      frames_[k].floor_event = true;
    } else if ((b.v_m_s - a.v_m_s).head<2>().norm() > options_.floor_event_dv_m_s) {
      // The bounce happened between the two rows: either may be the one
      // at the wall.
      if (std::min(to_wall(a.p_m), to_wall(b.p_m)) <= options_.floor_wall_margin_m) ++floor_wall_bounces_;
      else frames_[k].floor_event = true;
    }
    floor_events_ += frames_[k].floor_event ? 1 : 0;
    if (frames_[k].floor_event) {
      // The kick's instant: where the straight motions before (from a) and
      // after (back from b) meet, p_a + v_a s = p_b - v_b (h - s), solved
      // for s in the least-squares sense.
      const double h = b.t_s - a.t_s;
      const Eigen::Vector2d va = a.v_m_s.head<2>(), vb = b.v_m_s.head<2>();
      const Eigen::Vector2d d = va - vb;
      const Eigen::Vector2d r = (b.p_m - a.p_m).head<2>() - vb * h;
      double s = d.squaredNorm() > 1e-12 ? d.dot(r) / d.squaredNorm() : 0.5 * h;
      if (!std::isfinite(s)) s = 0.5 * h;
      frames_[k].event_t_s = a.t_s + std::clamp(s, 0.0, h);
    }
  }
}

Eigen::Vector2d LostFramesExperiment::floor_continuation(std::size_t e, std::size_t i) const {
  const BallTruth& a = truth_.balls[frames_[e - 1].truth_index];
  const Eigen::Vector2d v = a.v_m_s.head<2>();
  const double speed_m_s = v.norm();
  const double dt = frames_[i].t_s - a.t_s;
  if (!(speed_m_s > 0.0) || !(dt > 0.0)) return a.p_m.head<2>();
  // The braking the truth showed just before: unknown (none) when the last
  // speed change was itself an event's.
  double braking_m_s2 = 0.0;
  if (e >= 2 && !frames_[e - 1].floor_event) {
    const BallTruth& b = truth_.balls[frames_[e - 2].truth_index];
    const double h = a.t_s - b.t_s;
    if (h > 0.0) braking_m_s2 = std::max(0.0, (b.v_m_s.head<2>().norm() - speed_m_s) / h);
  }
  double travel_m = speed_m_s * dt;
  if (braking_m_s2 > 0.0) {
    const double moving_s = std::min(dt, speed_m_s / braking_m_s2);  // it stops at speed 0
    travel_m = speed_m_s * moving_s - 0.5 * braking_m_s2 * moving_s * moving_s;
  }
  return a.p_m.head<2>() + v / speed_m_s * travel_m;
}

std::vector<std::size_t> LostFramesExperiment::choose_deleted(double share, std::uint64_t seed) const {
  const std::size_t n = frames_.size();
  const std::size_t k = std::min<std::size_t>(n, static_cast<std::size_t>(std::llround(share * static_cast<double>(n))));
  std::vector<std::size_t> idx(n);
  for (std::size_t i = 0; i < n; ++i) idx[i] = i;
  // Partial Fisher-Yates with an explicit (portable) draw: std::shuffle and
  // the std distributions differ between standard libraries.
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < k; ++i) {
    const std::uint64_t range = n - i;
    const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % range;
    std::uint64_t r;
    do r = rng();
    while (r >= limit);  // rejection: no modulo bias
    std::swap(idx[i], idx[i + static_cast<std::size_t>(r % range)]);
  }
  idx.resize(k);
  std::sort(idx.begin(), idx.end());
  return idx;
}

LostFramesRunScore LostFramesExperiment::score(const std::vector<Eigen::Vector2d>& est, const std::vector<char>& has,
                                               const std::vector<char>& is_deleted) const {
  LostFramesRunScore s;
  std::vector<double> all, del;
  all.reserve(frames_.size());
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    if (!frames_[i].scored) continue;
    const bool d = is_deleted[i] != 0;
    ++s.frames;
    if (d) ++s.deleted_frames;
    if (!has[i]) {
      ++s.missing;
      if (d) ++s.missing_deleted;
      continue;
    }
    const double e = (est[i] - truth_.balls[frames_[i].truth_index].p_m.head<2>()).norm();
    all.push_back(e);
    if (d) del.push_back(e);
    if (e <= options_.within_m) {
      ++s.within;
      if (d) ++s.within_deleted;
    }
  }
  s.all = error_stats(std::move(all));
  s.deleted = error_stats(std::move(del));
  return s;
}

LostFramesRun LostFramesExperiment::run_with(Workspace& ws, double share, std::uint64_t seed,
                                             std::vector<std::size_t> deleted,
                                             std::vector<LostFramesSeriesRow>* series) const {
  const std::size_t n = frames_.size();
  LostFramesRun run;
  run.share = share;
  run.seed = seed;
  run.deleted = std::move(deleted);
  ws.is_deleted.assign(n, 0);
  for (std::size_t i : run.deleted) ws.is_deleted[i] = 1;
  ws.est.assign(n, Eigen::Vector2d::Zero());

  // (a) vigil on the masked copy.
  for (std::size_t i : run.deleted)
    for (std::size_t k : frames_[i].inputs) ws.inputs[k].frame->balls.clear();
  ws.has.assign(n, 0);
  {
    Tracker tracker(tracker_options_);
    run_inputs(ws.inputs, tracker, [&](const OutputTag& tag, const WorldState& w) {
      if (tag.input_index >= frame_of_packet_.size()) return;
      const long f = frame_of_packet_[tag.input_index];
      if (f < 0) return;
      const auto fi = static_cast<std::size_t>(f);
      if (w.balls.empty()) {
        ws.has[fi] = 0;  // the last output of the instant counts
      } else {
        ws.has[fi] = 1;
        ws.est[fi] = w.balls.front().p_F_m.head<2>();
      }
    });
  }
  for (std::size_t i : run.deleted)
    for (std::size_t k : frames_[i].inputs) ws.inputs[k].frame->balls = inputs_[k].frame->balls;
  run.vigil = score(ws.est, ws.has, ws.is_deleted);
  if (series) {
    series->assign(n, LostFramesSeriesRow{});
    for (std::size_t i = 0; i < n; ++i) {
      LostFramesSeriesRow& row = (*series)[i];
      row.t_s = frames_[i].t_s;
      row.deleted = ws.is_deleted[i] != 0;
      row.scored = frames_[i].scored;
      row.truth_m = truth_.balls[frames_[i].truth_index].p_m.head<2>();
      row.vigil_has = ws.has[i] != 0;
      row.vigil_m = ws.est[i];
    }
  }

  // (b) hold the last position.
  bool have = false;
  Eigen::Vector2d last = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (!ws.is_deleted[i]) {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      std::size_t count = 0;
      for (std::size_t k : frames_[i].inputs)
        for (const BallDetection& b : inputs_[k].frame->balls) {
          sum += b.p_F_m;
          ++count;
        }
      if (count > 0) {
        last = sum / static_cast<double>(count);
        have = true;
      }
    }
    ws.has[i] = have ? 1 : 0;
    ws.est[i] = last;
  }
  run.baseline = score(ws.est, ws.has, ws.is_deleted);
  if (series)
    for (std::size_t i = 0; i < n; ++i) {
      (*series)[i].baseline_has = ws.has[i] != 0;
      (*series)[i].baseline_m = ws.est[i];
    }

  // (c) the causal oracle floor: the truth, except after an event it has
  // not seen yet.
  long seen = -1;          // j: the latest kept frame with a ball detection
  long first_unseen = -1;  // e: the first event after it, if any
  for (std::size_t i = 0; i < n; ++i) {
    if (!ws.is_deleted[i] && !frames_[i].inputs.empty()) {
      seen = static_cast<long>(i);
      first_unseen = -1;
    } else if (frames_[i].floor_event && first_unseen < 0) {
      first_unseen = static_cast<long>(i);
    }
    ws.has[i] = seen >= 0 ? 1 : 0;
    if (seen < 0) ws.est[i] = Eigen::Vector2d::Zero();
    else if (first_unseen < 0) ws.est[i] = truth_.balls[frames_[i].truth_index].p_m.head<2>();
    else ws.est[i] = floor_continuation(static_cast<std::size_t>(first_unseen), i);
  }
  run.floor = score(ws.est, ws.has, ws.is_deleted);
  if (series)
    for (std::size_t i = 0; i < n; ++i) {
      (*series)[i].floor_has = ws.has[i] != 0;
      (*series)[i].floor_m = ws.est[i];
    }

  // (d) the noisy floor: the truth plus the error of its kick velocity,
  // dv * (t - t_kick), dv fitted to the noise of the sightings since the
  // kick (see the header).
  {
    long noisy_seen = -1, latest_event = -1, unseen = -1;
    TimeS kick_t_s = frames_.front().t_s;  // the start counts as a kick with no sighting yet
    Eigen::Vector2d kick_v_m_s = truth_.balls[frames_.front().truth_index].v_m_s.head<2>();  // true, after it
    double sum_tau2 = 0.0;                 // sum tau_j^2
    Eigen::Vector2d sum_tau_n = Eigen::Vector2d::Zero();  // sum tau_j n_j
    Eigen::Vector2d held_dv = Eigen::Vector2d::Zero();    // dv and t_kick while a kick is unseen
    TimeS held_kick_t_s = kick_t_s;
    // The fit, its velocity capped at the tracker's maximum ball speed (as
    // a tracker caps it): one sighting just after a kick divides its noise
    // by a tiny tau.
    const double max_speed_m_s = tracker_options_.ball_filter.max_speed_m_s;
    auto dv = [&]() -> Eigen::Vector2d {
      if (!(sum_tau2 > 0.0)) return Eigen::Vector2d::Zero();
      const Eigen::Vector2d fit = sum_tau_n / sum_tau2;
      const Eigen::Vector2d v = kick_v_m_s + fit;
      return v.norm() > max_speed_m_s ? Eigen::Vector2d(v * (max_speed_m_s / v.norm()) - kick_v_m_s) : fit;
    };
    for (std::size_t i = 0; i < n; ++i) {
      const Frame& f = frames_[i];
      if (f.floor_event) {
        if (unseen < 0) {
          unseen = static_cast<long>(i);
          held_dv = dv();
          held_kick_t_s = kick_t_s;
        }
        latest_event = static_cast<long>(i);
      }
      if (!ws.is_deleted[i] && !f.noise_m.empty()) {
        if (latest_event > noisy_seen) {
          // The first sighting since a kick: its velocity is learnt anew,
          // from the latest kick on (the trajectory since is known, but for it).
          kick_t_s = frames_[static_cast<std::size_t>(latest_event)].event_t_s;
          kick_v_m_s = truth_.balls[frames_[static_cast<std::size_t>(latest_event)].truth_index].v_m_s.head<2>();
          sum_tau2 = 0.0;
          sum_tau_n.setZero();
        }
        const double tau_s = f.t_s - kick_t_s;
        for (const Eigen::Vector2d& noise : f.noise_m) {
          sum_tau2 += tau_s * tau_s;
          sum_tau_n += tau_s * noise;
        }
        noisy_seen = static_cast<long>(i);
        unseen = -1;
      }
      ws.has[i] = noisy_seen >= 0 ? 1 : 0;
      const Eigen::Vector2d truth_m = truth_.balls[f.truth_index].p_m.head<2>();
      if (noisy_seen < 0) ws.est[i] = Eigen::Vector2d::Zero();
      else if (unseen < 0) ws.est[i] = truth_m + dv() * (f.t_s - kick_t_s);
      else ws.est[i] = floor_continuation(static_cast<std::size_t>(unseen), i) + held_dv * (f.t_s - held_kick_t_s);
    }
  }
  run.floor_noisy = score(ws.est, ws.has, ws.is_deleted);
  if (series)
    for (std::size_t i = 0; i < n; ++i) {
      (*series)[i].floor_noisy_has = ws.has[i] != 0;
      (*series)[i].floor_noisy_m = ws.est[i];
    }
  return run;
}

LostFramesRun LostFramesExperiment::run_once(double share, std::uint64_t seed,
                                             std::vector<LostFramesSeriesRow>* series) const {
  Workspace ws;
  ws.inputs = inputs_;
  return run_with(ws, share, seed, choose_deleted(share, seed), series);
}

LostFramesRun LostFramesExperiment::run_deleted(std::vector<std::size_t> deleted,
                                                std::vector<LostFramesSeriesRow>* series) const {
  for (std::size_t i : deleted)
    if (i >= frames_.size())
      throw std::invalid_argument(
          fmt::format("lost frames: frame {} cannot be deleted: there are {} frames", i, frames_.size()));
  std::sort(deleted.begin(), deleted.end());
  deleted.erase(std::unique(deleted.begin(), deleted.end()), deleted.end());
  const double share = static_cast<double>(deleted.size()) / static_cast<double>(frames_.size());
  Workspace ws;
  ws.inputs = inputs_;
  return run_with(ws, share, 0, std::move(deleted), series);
}

LostFramesSummary summarize_runs(const std::vector<const LostFramesRunScore*>& runs) {
  LostFramesSummary s;
  s.runs = static_cast<int>(runs.size());
  std::vector<double> rmse_del, mean_del, rmse_all, median_all, p95_all, within, within_del, missing;
  for (const LostFramesRunScore* r : runs) {
    const bool has_del = r->deleted.n > 0, has_all = r->all.n > 0;
    rmse_del.push_back(has_del ? r->deleted.rmse : kNaN);
    mean_del.push_back(has_del ? r->deleted.mean : kNaN);
    rmse_all.push_back(has_all ? r->all.rmse : kNaN);
    median_all.push_back(has_all ? r->all.median : kNaN);
    p95_all.push_back(has_all ? r->all.p95 : kNaN);
    within.push_back(r->frames ? r->within_share() : kNaN);
    within_del.push_back(r->deleted_frames ? r->within_deleted_share() : kNaN);
    missing.push_back(r->frames ? static_cast<double>(r->missing) / static_cast<double>(r->frames) : kNaN);
  }
  const MeanStd a = mean_std(rmse_del), b = mean_std(mean_del), c = mean_std(rmse_all), w = mean_std(within);
  s.rmse_deleted_m = a.mean;
  s.rmse_deleted_std_m = a.std;
  s.mean_deleted_m = b.mean;
  s.mean_deleted_std_m = b.std;
  s.rmse_all_m = c.mean;
  s.rmse_all_std_m = c.std;
  s.median_all_m = mean_std(median_all).mean;
  s.p95_all_m = mean_std(p95_all).mean;
  s.within_share = w.mean;
  s.within_share_std = w.std;
  s.within_deleted_share = mean_std(within_del).mean;
  s.missing_share = mean_std(missing).mean;
  return s;
}

LostFramesResult LostFramesExperiment::run(const LostFramesProgress& progress) const {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t runs = static_cast<std::size_t>(options_.runs);
  const std::size_t total = options_.shares.size() * runs;
  LostFramesResult result;
  result.frames = frames_.size();
  result.frames_with_ball = frames_with_ball_;
  result.scored_frames = scored_frames_;
  result.placements = placements_;
  result.camera_frames = camera_frames_;
  result.unmatched_camera_frames = unmatched_;
  result.floor_events = floor_events_;
  result.floor_wall_bounces = floor_wall_bounces_;
  result.floor_geometry = floor_geometry_;
  result.runs = options_.runs;
  result.all_runs.resize(total);

  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex progress_mutex;
  auto worker = [&] {
    Workspace ws;
    ws.inputs = inputs_;
    for (std::size_t job = next++; job < total; job = next++) {
      const double share = options_.shares[job / runs];
      const std::uint64_t seed = options_.base_seed + job % runs;
      result.all_runs[job] = run_with(ws, share, seed, choose_deleted(share, seed));
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, total);
      }
    }
  };
  std::size_t threads = options_.threads == 0 ? std::max(1u, std::thread::hardware_concurrency())
                                              : static_cast<std::size_t>(options_.threads);
  threads = std::min(threads, total);
  if (threads <= 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (std::size_t k = 0; k < threads; ++k) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }

  for (std::size_t si = 0; si < options_.shares.size(); ++si) {
    LostFramesShareResult sr;
    sr.share = options_.shares[si];
    std::vector<const LostFramesRunScore*> v, b, f, fn;
    for (std::size_t r = 0; r < runs; ++r) {
      const LostFramesRun& run = result.all_runs[si * runs + r];
      sr.deleted_frames = run.deleted.size();
      v.push_back(&run.vigil);
      b.push_back(&run.baseline);
      f.push_back(&run.floor);
      fn.push_back(&run.floor_noisy);
    }
    sr.vigil = summarize_runs(v);
    sr.baseline = summarize_runs(b);
    sr.floor = summarize_runs(f);
    sr.floor_noisy = summarize_runs(fn);
    result.shares.push_back(sr);
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

std::string lost_frames_csv(const LostFramesResult& r) {
  std::string s =
      "share,method,runs,rmse_deleted_m,mean_deleted_m,rmse_all_m,median_all_m,p95_all_m,within_100mm,rmse_all_std_m,"
      "mean_deleted_std_m,rmse_deleted_std_m,within_100mm_std,within_100mm_deleted,missing_share,deleted_frames,"
      "frames\n";
  for (const LostFramesShareResult& sr : r.shares) {
    for (LostFramesMethod m : kLostFramesMethods) {
      const LostFramesSummary& x = sr.summary(m);
      s += fmt::format("{:.4f},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", sr.share, method_name(m), x.runs,
                       num(x.rmse_deleted_m), num(x.mean_deleted_m), num(x.rmse_all_m), num(x.median_all_m),
                       num(x.p95_all_m), num(x.within_share), num(x.rmse_all_std_m), num(x.mean_deleted_std_m),
                       num(x.rmse_deleted_std_m), num(x.within_share_std), num(x.within_deleted_share),
                       num(x.missing_share), sr.deleted_frames, r.frames);
    }
  }
  return s;
}

std::string lost_frames_json(const LostFramesResult& r, const std::string& capture, int indent) {
  auto summary = [](const LostFramesSummary& x) {
    auto v = [](double d) { return std::isfinite(d) ? nlohmann::json(d) : nlohmann::json(nullptr); };
    return nlohmann::json{{"runs", x.runs},
                          {"rmse_deleted_m", v(x.rmse_deleted_m)},
                          {"rmse_deleted_std_m", v(x.rmse_deleted_std_m)},
                          {"mean_deleted_m", v(x.mean_deleted_m)},
                          {"mean_deleted_std_m", v(x.mean_deleted_std_m)},
                          {"rmse_all_m", v(x.rmse_all_m)},
                          {"rmse_all_std_m", v(x.rmse_all_std_m)},
                          {"median_all_m", v(x.median_all_m)},
                          {"p95_all_m", v(x.p95_all_m)},
                          {"within_100mm", v(x.within_share)},
                          {"within_100mm_std", v(x.within_share_std)},
                          {"within_100mm_deleted", v(x.within_deleted_share)},
                          {"missing_share", v(x.missing_share)}};
  };
  nlohmann::json shares = nlohmann::json::array();
  for (const LostFramesShareResult& sr : r.shares) {
    nlohmann::json row{{"share", sr.share}, {"deleted_frames", sr.deleted_frames}};
    for (LostFramesMethod m : kLostFramesMethods) row[method_name(m)] = summary(sr.summary(m));
    shares.push_back(std::move(row));
  }
  nlohmann::json j{{"experiment", "lost-frames"},
                   {"capture", capture},
                   {"frames", r.frames},
                   {"frames_with_ball", r.frames_with_ball},
                   {"scored_frames", r.scored_frames},
                   {"placements", r.placements},
                   {"camera_frames", r.camera_frames},
                   {"unmatched_camera_frames", r.unmatched_camera_frames},
                   {"floor_events", r.floor_events},
                   {"floor_wall_bounces", r.floor_wall_bounces},
                   {"floor_geometry", r.floor_geometry},
                   {"runs", r.runs},
                   {"wall_s", r.wall_s},
                   {"shares", shares}};
  return j.dump(indent);
}

std::string format_lost_frames_table(const LostFramesResult& r) {
  auto mm = [](double m) { return std::isfinite(m) ? fmt::format("{:.1f}", 1e3 * m) : std::string("-"); };
  auto pct = [](double x) { return std::isfinite(x) ? fmt::format("{:.1f} %", 100 * x) : std::string("-"); };
  std::string s = fmt::format("{:>6} {:>8} | {:^31} | {:^31} | {:>6}\n", "share", "deleted", "rmse_del, mm",
                              "<100mm, all frames", "gain");
  s += fmt::format("{:>6} {:>8} | {:>7} {:>7} {:>7} {:>7} | {:>7} {:>7} {:>7} {:>7} | {:>6}\n", "", "frames", "vigil",
                   "hold", "floor", "noisy", "vigil", "hold", "floor", "noisy", "x");
  for (const LostFramesShareResult& sr : r.shares) {
    const double g = sr.baseline.rmse_deleted_m / sr.vigil.rmse_deleted_m;
    s += fmt::format("{:>6.2f} {:>8} | {:>7} {:>7} {:>7} {:>7} | {:>7} {:>7} {:>7} {:>7} | {:>6}\n", sr.share,
                     sr.deleted_frames, mm(sr.vigil.rmse_deleted_m), mm(sr.baseline.rmse_deleted_m),
                     mm(sr.floor.rmse_deleted_m), mm(sr.floor_noisy.rmse_deleted_m), pct(sr.vigil.within_share),
                     pct(sr.baseline.within_share), pct(sr.floor.within_share), pct(sr.floor_noisy.within_share),
                     std::isfinite(g) ? fmt::format("{:.2f}", g) : std::string("-"));
  }
  return s;
}

std::string lost_frames_series_csv(const std::vector<LostFramesSeriesRow>& series) {
  std::string s =
      "t_s,deleted,scored,truth_x_m,truth_y_m,vigil_x_m,vigil_y_m,vigil_error_m,hold_x_m,hold_y_m,hold_error_m,"
      "floor_x_m,floor_y_m,floor_error_m,floor_noisy_x_m,floor_noisy_y_m,floor_noisy_error_m\n";
  auto est = [](bool has, const Eigen::Vector2d& p, const Eigen::Vector2d& truth) {
    return has ? fmt::format("{:.5f},{:.5f},{:.5f}", p.x(), p.y(), (p - truth).norm()) : std::string(",,");
  };
  for (const LostFramesSeriesRow& r : series)
    s += fmt::format("{:.6f},{},{},{:.5f},{:.5f},{},{},{},{}\n", r.t_s, r.deleted ? 1 : 0, r.scored ? 1 : 0,
                     r.truth_m.x(), r.truth_m.y(), est(r.vigil_has, r.vigil_m, r.truth_m),
                     est(r.baseline_has, r.baseline_m, r.truth_m), est(r.floor_has, r.floor_m, r.truth_m),
                     est(r.floor_noisy_has, r.floor_noisy_m, r.truth_m));
  return s;
}

}  // namespace vigil
