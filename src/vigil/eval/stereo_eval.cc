#include "vigil/eval/stereo_eval.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "vigil/eval/csv_table.h"

namespace vigil {
namespace {

// Instants are matched on a 0.1 ms grid: outputs and truth are both written
// with microsecond precision on (multiples of) a millisecond grid.
long long instant_key(double t_s) { return std::llround(t_s * 1e4); }

struct TruthSeries {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p, v;
  // Truth at t by the nearest sample moved on by its velocity (the samples
  // are 1 ms apart: the neglected g dt^2 / 2 is below 2 micrometres).
  bool at(double t_s, Eigen::Vector3d* out) const {
    if (t.empty() || t_s < t.front() - 1e-3 || t_s > t.back() + 1e-3) return false;
    auto it = std::lower_bound(t.begin(), t.end(), t_s);
    std::size_t i = static_cast<std::size_t>(it - t.begin());
    if (i == t.size() || (i > 0 && t_s - t[i - 1] < t[i] - t_s)) --i;
    if (std::abs(t[i] - t_s) > 2e-3) return false;  // a gap in the truth (ball not present)
    *out = p[i] + v[i] * (t_s - t[i]);
    return true;
  }
};

bool in_view_of_all(const CameraRig& rig, const Eigen::Vector3d& p) {
  for (const PinholeCamera& c : rig.cameras()) {
    const auto px = c.project(p);
    if (!px || !c.in_image(*px)) return false;
  }
  return true;
}

// The whole ball inside some camera's image: what "back in view" means for
// a re-entry (a ball cut by the image edge cannot be measured whole).
bool wholly_in_view_of_any(const CameraRig& rig, const Eigen::Vector3d& p, double radius_m) {
  for (const PinholeCamera& c : rig.cameras()) {
    const auto px = c.project(p);
    const double depth = c.to_camera(p).z();
    if (px && depth > 0 && c.in_image(*px, radius_m * c.focal_px() / depth + 1.0)) return true;
  }
  return false;
}

void add_stats_row(std::ostringstream& os, const char* name, const ErrorStats& s) {
  char line[200];
  std::snprintf(line, sizeof line, "  %-28s %8zu %9.2f %9.2f %9.2f %9.2f\n", name, s.n, s.rmse * 1e3,
                s.median * 1e3, s.p95 * 1e3, s.max * 1e3);
  os << line;
}

void add_stats_json(std::ostringstream& os, const char* name, const ErrorStats& s, bool comma = true) {
  os << "\"" << name << "\": {\"n\": " << s.n << ", \"rmse_m\": " << s.rmse << ", \"median_m\": " << s.median
     << ", \"p95_m\": " << s.p95 << ", \"max_m\": " << s.max << "}" << (comma ? ", " : "");
}

}  // namespace

StereoEvalResult evaluate_stereo(const CameraRig& rig, const std::filesystem::path& truth_path,
                                 const std::filesystem::path& tracks_path,
                                 const std::filesystem::path& points_path, const StereoEvalOptions& o) {
  StereoEvalResult r;
  const CsvTable truth =
      CsvTable::read(truth_path, {"t_s", "ball_id", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"});
  const CsvTable tracks = CsvTable::read(tracks_path, {"t_s", "ball_id", "x_m", "y_m", "z_m"});

  std::map<int, TruthSeries> series;
  std::map<long long, std::vector<std::pair<int, Eigen::Vector3d>>> truth_at;
  for (std::size_t i = 0; i < truth.rows(); ++i) {
    const int ball = static_cast<int>(truth.column("ball_id")[i]);
    const double t = truth.column("t_s")[i];
    const Eigen::Vector3d p(truth.column("x_m")[i], truth.column("y_m")[i], truth.column("z_m")[i]);
    const Eigen::Vector3d v(truth.column("vx_m_s")[i], truth.column("vy_m_s")[i], truth.column("vz_m_s")[i]);
    TruthSeries& s = series[ball];
    s.t.push_back(t);
    s.p.push_back(p);
    s.v.push_back(v);
    truth_at[instant_key(t)].push_back({ball, p});
  }
  for (auto& [ball, s] : series) {
    // Sort by time (the file is written in time order; be safe).
    std::vector<std::size_t> idx(s.t.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return s.t[a] < s.t[b]; });
    TruthSeries sorted;
    for (std::size_t i : idx) sorted.t.push_back(s.t[i]), sorted.p.push_back(s.p[i]), sorted.v.push_back(s.v[i]);
    s = std::move(sorted);
  }

  // 1 kHz outputs, instant by instant: greedy nearest assignment within the
  // match radius.
  std::map<long long, std::vector<std::pair<int, Eigen::Vector3d>>> out_at;
  std::map<long long, double> out_time;
  for (std::size_t i = 0; i < tracks.rows(); ++i) {
    const double t = tracks.column("t_s")[i];
    out_at[instant_key(t)].push_back(
        {static_cast<int>(tracks.column("ball_id")[i]),
         Eigen::Vector3d(tracks.column("x_m")[i], tracks.column("y_m")[i], tracks.column("z_m")[i])});
    out_time[instant_key(t)] = t;
  }
  std::vector<double> err_in, err_out;
  std::map<int, int> track_ball;  // track -> ball it last followed
  std::map<int, int> ball_track;  // ball -> track that last followed it
  // Score the instants where the sensor produced output at all (from its
  // first output to its last), whether or not a ball was tracked then.
  if (!out_time.empty()) {
    const long long first = out_time.begin()->first, last = out_time.rbegin()->first;
    for (const auto& [key, balls] : truth_at) {
      if (key < first || key > last) continue;
      const auto found = out_at.find(key);
      static const std::vector<std::pair<int, Eigen::Vector3d>> kNone;
      const auto& outs = found == out_at.end() ? kNone : found->second;
      struct Pair { double d; int ti; int oi; };
      std::vector<Pair> pairs;
      for (std::size_t ti = 0; ti < balls.size(); ++ti)
        for (std::size_t oi = 0; oi < outs.size(); ++oi) {
          const double d = (balls[ti].second - outs[oi].second).norm();
          if (d < o.match_radius_m) pairs.push_back({d, static_cast<int>(ti), static_cast<int>(oi)});
        }
      std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
      std::vector<bool> t_used(balls.size(), false), o_used(outs.size(), false);
      for (const Pair& p : pairs) {
        if (t_used[p.ti] || o_used[p.oi]) continue;
        t_used[p.ti] = o_used[p.oi] = true;
        const int ball = balls[p.ti].first, track = outs[p.oi].first;
        const bool view = in_view_of_all(rig, balls[p.ti].second);
        (view ? err_in : err_out).push_back(p.d);
        (view ? r.matched_in_view : r.matched_out_of_view)++;
        if (auto it = track_ball.find(track); it != track_ball.end() && it->second != ball) ++r.identity_swaps;
        if (auto it = ball_track.find(ball); it != ball_track.end() && it->second != track) ++r.track_breaks;
        track_ball[track] = ball;
        ball_track[ball] = track;
      }
      for (std::size_t ti = 0; ti < balls.size(); ++ti)
        (in_view_of_all(rig, balls[ti].second) ? r.instants_in_view : r.instants_out_of_view)++;
    }
  }
  r.output_in_view = error_stats(err_in);
  r.output_out_of_view = error_stats(err_out);

  if (points_path.empty()) return r;
  const CsvTable points = CsvTable::read(
      points_path, {"t_s", "track_id", "cameras", "pred_x_m", "pred_y_m", "pred_z_m", "x_m", "y_m", "z_m"});
  // Field by field: each true ball's nearest track point.
  std::map<long long, std::vector<std::size_t>> rows_at;
  std::vector<long long> field_keys;
  // Only confirmed tracks: a tentative one (a ghost pairing, a ball being
  // acquired) is not an output.
  const bool has_confirmed = points.has("confirmed");
  for (std::size_t i = 0; i < points.rows(); ++i)
    if (!has_confirmed || points.column("confirmed")[i] > 0.5)
      rows_at[instant_key(points.column("t_s")[i])].push_back(i);
  std::vector<double> e_raw, e_est, e_pred;
  auto vec = [&](const char* x, const char* y, const char* z, std::size_t i) {
    return Eigen::Vector3d(points.column(x)[i], points.column(y)[i], points.column(z)[i]);
  };
  // Each field's true balls and track points, paired one to one, nearest
  // first (by the estimate), as the 1 kHz outputs are. A track point is
  // scored for one ball only: when a ball had no track of its own (two
  // balls in one hand, a ball being re-acquired), the nearest point is the
  // other ball's, and scoring it twice would charge that ball's raw
  // triangulation and estimate to both.
  std::map<long long, std::map<int, std::size_t>> assigned;  // field -> ball -> points row
  for (const auto& [key, rows] : rows_at) {
    const double t = points.column("t_s")[rows.front()];
    struct Pair { double d; int ball; std::size_t row; };
    std::vector<Pair> pairs;
    for (const auto& [ball, s] : series) {
      Eigen::Vector3d truth_p;
      if (!s.at(t, &truth_p)) continue;
      for (std::size_t i : rows) {
        const double d = (vec("x_m", "y_m", "z_m", i) - truth_p).norm();
        if (d < o.match_radius_m * 2.0) pairs.push_back({d, ball, i});
      }
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.d < b.d; });
    std::map<int, std::size_t>& field = assigned[key];
    std::vector<std::size_t> rows_used;
    for (const Pair& p : pairs) {
      if (field.count(p.ball) || std::find(rows_used.begin(), rows_used.end(), p.row) != rows_used.end()) continue;
      field[p.ball] = p.row;
      rows_used.push_back(p.row);
    }
  }
  for (const auto& [ball, s] : series) {
    bool was_out = false;
    double out_since = 0.0;
    long pending = -1;  // index of a re-entry not yet measured
    int fields_since_back = 0;
    for (const auto& [key, rows] : rows_at) {
      const double t = points.column("t_s")[rows.front()];
      Eigen::Vector3d truth_p;
      if (!s.at(t, &truth_p)) continue;
      const std::map<int, std::size_t>& field = assigned[key];
      const auto mine = field.find(ball);
      const long best = mine == field.end() ? -1 : static_cast<long>(mine->second);
      const double best_d =
          best < 0 ? NAN : (vec("x_m", "y_m", "z_m", static_cast<std::size_t>(best)) - truth_p).norm();
      const bool view_all = in_view_of_all(rig, truth_p);
      const bool view_any = wholly_in_view_of_any(rig, truth_p, o.ball_radius_m);
      if (best >= 0 && view_all) {
        const std::size_t i = static_cast<std::size_t>(best);
        e_est.push_back(best_d);
        e_pred.push_back((vec("pred_x_m", "pred_y_m", "pred_z_m", i) - truth_p).norm());
        if (points.has("raw_x_m") && !std::isnan(points.column("raw_x_m")[i]))
          e_raw.push_back((vec("raw_x_m", "raw_y_m", "raw_z_m", i) - truth_p).norm());
      }
      if (pending >= 0) {
        if (best >= 0 && points.column("cameras")[static_cast<std::size_t>(best)] >= 1) {
          r.reentries[static_cast<std::size_t>(pending)].fields_to_measure = fields_since_back;
          pending = -1;
        } else if (++fields_since_back > 60) {
          pending = -1;  // never measured again
        }
      }
      if (!view_any) {
        if (!was_out) out_since = t;
        was_out = true;
      } else if (was_out) {
        was_out = false;
        if (t - out_since >= o.min_out_of_view_s) {
          Reentry e;
          e.ball = ball;
          e.t_back_s = t;
          e.out_of_view_s = t - out_since;
          if (best >= 0) {
            const std::size_t i = static_cast<std::size_t>(best);
            e.prediction_error_m = (vec("pred_x_m", "pred_y_m", "pred_z_m", i) - truth_p).norm();
            e.estimate_error_m = best_d;
            if (points.column("cameras")[i] >= 1) e.fields_to_measure = 0;
          }
          r.reentries.push_back(e);
          if (r.reentries.back().fields_to_measure < 0) {
            pending = static_cast<long>(r.reentries.size()) - 1;
            fields_since_back = 1;
          }
        }
      }
    }
  }
  r.raw_in_view = error_stats(e_raw);
  r.estimate_in_view = error_stats(e_est);
  r.prediction_in_view = error_stats(e_pred);
  return r;
}

std::string StereoEvalResult::table() const {
  std::ostringstream os;
  os << "  3D position error, mm             n      rmse    median       p95       max\n";
  add_stats_row(os, "1 kHz output, in view", output_in_view);
  add_stats_row(os, "1 kHz output, out of view", output_out_of_view);
  add_stats_row(os, "raw triangulation (fields)", raw_in_view);
  add_stats_row(os, "estimate (fields)", estimate_in_view);
  add_stats_row(os, "prediction (fields)", prediction_in_view);
  char line[256];
  std::snprintf(line, sizeof line,
                "  estimate / raw RMSE: %.3f; in view, no track: %.3f %% of %ld ball-instants\n"
                "  identity swaps: %d, track breaks: %d\n",
                estimate_over_raw(), 100.0 * lost_share_in_view(), instants_in_view, identity_swaps, track_breaks);
  os << line;
  if (!reentries.empty()) {
    int first_field = 0;
    double worst = 0.0;
    for (const Reentry& e : reentries) {
      first_field += e.fields_to_measure == 0 ? 1 : 0;
      if (!std::isnan(e.prediction_error_m)) worst = std::max(worst, e.prediction_error_m);
    }
    std::snprintf(line, sizeof line,
                  "  re-entries after flights out of view: %zu, measured in the first field back: %d, "
                  "worst prediction error then: %.1f mm\n",
                  reentries.size(), first_field, worst * 1e3);
    os << line;
  }
  return os.str();
}

std::string StereoEvalResult::json() const {
  std::ostringstream os;
  os.precision(9);
  os << "{";
  add_stats_json(os, "output_in_view", output_in_view);
  add_stats_json(os, "output_out_of_view", output_out_of_view);
  add_stats_json(os, "raw_in_view", raw_in_view);
  add_stats_json(os, "estimate_in_view", estimate_in_view);
  add_stats_json(os, "prediction_in_view", prediction_in_view);
  const double ratio = estimate_over_raw();
  os << "\"estimate_over_raw\": " << (std::isnan(ratio) ? std::string("null") : std::to_string(ratio))
     << ", \"lost_share_in_view\": " << lost_share_in_view() << ", \"instants_in_view\": " << instants_in_view
     << ", \"identity_swaps\": " << identity_swaps << ", \"track_breaks\": " << track_breaks
     << ", \"reentries\": [";
  for (std::size_t i = 0; i < reentries.size(); ++i) {
    const Reentry& e = reentries[i];
    auto num = [](double v) { return std::isnan(v) ? std::string("null") : std::to_string(v); };
    os << (i ? ", " : "") << "{\"ball\": " << e.ball << ", \"t_back_s\": " << e.t_back_s
       << ", \"out_of_view_s\": " << e.out_of_view_s << ", \"fields_to_measure\": " << e.fields_to_measure
       << ", \"prediction_error_m\": " << num(e.prediction_error_m)
       << ", \"estimate_error_m\": " << num(e.estimate_error_m) << "}";
  }
  os << "]}";
  return os.str();
}

}  // namespace vigil
