#include "vigil/stereo/eval/stereo_eval.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "vigil/core/csv_line.h"
#include "vigil/core/csv_table.h"
#include "vigil/stereo/eval/oracle_floor.h"

namespace vigil {
namespace {

// Instants are matched on a 0.1 ms grid: outputs and truth are both written
// with microsecond precision on (multiples of) a millisecond grid.
long long instant_key(double t_s) { return std::llround(t_s * 1e4); }

struct TruthSeries {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> p, v;
  std::vector<int> in_flight;  // -1: the truth does not say
  // The nearest sample, or -1 where the ball is not present.
  long nearest(double t_s) const {
    if (t.empty() || t_s < t.front() - 1e-3 || t_s > t.back() + 1e-3) return -1;
    auto it = std::lower_bound(t.begin(), t.end(), t_s);
    std::size_t i = static_cast<std::size_t>(it - t.begin());
    if (i == t.size() || (i > 0 && t_s - t[i - 1] < t[i] - t_s)) --i;
    if (std::abs(t[i] - t_s) > 2e-3) return -1;  // a gap in the truth (ball not present)
    return static_cast<long>(i);
  }
  // Truth at t by the nearest sample moved on by its velocity (the samples
  // are 1 ms apart: the neglected g dt^2 / 2 is below 2 micrometres).
  bool at(double t_s, Eigen::Vector3d* out) const {
    const long i = nearest(t_s);
    if (i < 0) return false;
    *out = p[static_cast<std::size_t>(i)] + v[static_cast<std::size_t>(i)] * (t_s - t[static_cast<std::size_t>(i)]);
    return true;
  }
  // The stretches the ball is present without a break (where nearest()
  // finds it throughout): [first, last] sample times.
  std::vector<std::pair<double, double>> stretches() const {
    std::vector<std::pair<double, double>> out;
    for (std::size_t i = 0; i < t.size(); ++i)
      if (i == 0 || t[i] - t[i - 1] > 4e-3)
        out.push_back({t[i], t[i]});
      else
        out.back().second = t[i];
    return out;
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

// `vigil sim juggle`'s events.csv: t_s,ball_id,kind,... per ball. Errors name
// the file and the line.
std::map<int, std::vector<PhaseEvent>> read_phase_events(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + name);
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(name + ": empty file, expected a header");
  const std::vector<std::string> header = split_csv_line(line);
  auto column = [&](const char* c) {
    const auto it = std::find(header.begin(), header.end(), c);
    if (it == header.end()) throw std::runtime_error(name + ": line 1: no column '" + c + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t c_t = column("t_s"), c_ball = column("ball_id"), c_kind = column("kind");
  std::map<int, std::vector<PhaseEvent>> out;
  long line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split_csv_line(line);
    const std::string where = name + ": line " + std::to_string(line_no) + ": ";
    auto number = [&](std::size_t c, const char* what) {
      const char* text = c < cells.size() ? cells[c].c_str() : "";
      char* end = nullptr;
      const double v = std::strtod(text, &end);
      if (*text == '\0' || *end != '\0' || !std::isfinite(v))
        throw std::runtime_error(where + "column '" + what + "' is not a finite number");
      return v;
    };
    PhaseEvent e;
    e.t_s = number(c_t, "t_s");
    const double ball = number(c_ball, "ball_id");
    if (ball != std::floor(ball)) throw std::runtime_error(where + "column 'ball_id' is not an integer");
    const std::string kind = c_kind < cells.size() ? cells[c_kind] : "";
    if (kind == "throw")
      e.kind = PhaseEventKind::kThrow;
    else if (kind == "catch")
      e.kind = PhaseEventKind::kCatch;
    else if (kind == "impact")
      e.kind = PhaseEventKind::kImpact;
    else
      throw std::runtime_error(where + "kind '" + kind + "' is not throw, catch or impact");
    out[static_cast<int>(ball)].push_back(e);
  }
  return out;
}

// A number from the scenario's meta.yaml ("key: value" lines), NaN without.
double scenario_meta(const std::filesystem::path& truth_path, const std::string& key) {
  std::ifstream in(truth_path.parent_path() / "meta.yaml");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + ":", 0) == 0) return std::strtod(line.c_str() + key.size() + 1, nullptr);
  return NAN;
}

// One field of a ball's history for the floor.
struct FloorField {
  double t_s;
  Eigen::Vector3d raw_m, estimate_m, truth_m;
  int in_flight;  // the truth's; -1 unknown
  bool scored;    // in view: one of the fields the estimate / raw ratio scores
};

void add_floor_row(std::ostringstream& os, const char* name, const OracleFloorScores::Row& r) {
  char line[200];
  auto ratio = [](const ErrorStats& a, const ErrorStats& b) { return b.rmse > 0 ? a.rmse / b.rmse : NAN; };
  std::snprintf(line, sizeof line, "    %-26s %8zu %9.3f %11.3f %10.3f %14.3f %13.3f\n", name, r.raw.n,
                r.raw.rmse * 1e3, r.floor.rmse * 1e3, ratio(r.floor, r.raw), r.estimate.rmse * 1e3,
                ratio(r.estimate, r.raw));
  os << line;
}

// The floor on every ball's history: fitted stretch by stretch of the
// truth (a ball absent for a while starts again), scored on the in-view
// fields.
OracleFloorScores score_oracle_floor(const std::map<int, std::vector<FloorField>>& history,
                                     const std::map<int, TruthSeries>& series,
                                     const std::map<int, std::vector<PhaseEvent>>& events,
                                     const OracleFloorOptions& fo) {
  OracleFloorScores f;
  f.gravity_m_s2 = fo.gravity_m_s2;
  f.hand_knot_interval_s = fo.hand_knot_interval_s;
  std::vector<double> raw[3], floor[3], est[3];  // all, in flight, in a hand
  for (const auto& [ball, fields] : history) {
    static const std::vector<PhaseEvent> kNone;
    const auto found = events.find(ball);
    const std::vector<PhaseEvent>& ball_events = found == events.end() ? kNone : found->second;
    for (const auto& [from_s, to_s] : series.at(ball).stretches()) {
      std::vector<double> t;
      std::vector<Eigen::Vector3d> p;
      std::vector<const FloorField*> mine;
      for (const FloorField& ff : fields)
        if (ff.t_s >= from_s - 2e-3 && ff.t_s <= to_s + 2e-3) {
          t.push_back(ff.t_s);
          p.push_back(ff.raw_m);
          mine.push_back(&ff);
        }
      if (t.empty()) continue;
      std::vector<PhaseEvent> ev;
      for (const PhaseEvent& e : ball_events)
        if (e.t_s >= from_s - 1e-6 && e.t_s <= to_s + 1e-6) {
          ev.push_back(e);
          f.impacts += e.kind == PhaseEventKind::kImpact ? 1 : 0;
        }
      const OracleFloorSeries s = oracle_floor(ev, t, p, fo);
      ++f.histories;
      f.max_parameters = std::max(f.max_parameters, s.parameters);
      f.inconsistent_events += s.inconsistent_events;
      for (std::size_t k = 0; k < t.size(); ++k) {
        const FloorField& ff = *mine[k];
        if (!ff.scored) continue;
        if (!s.points[k].determined) {
          ++f.rank_deficient_fields;
          if (s.points[k].variance_factor > 1.0 - 1e-9) ++f.raw_point_fields;
        }
        for (int split : {0, ff.in_flight == 1 ? 1 : ff.in_flight == 0 ? 2 : -1}) {
          if (split < 0) continue;
          raw[split].push_back((ff.raw_m - ff.truth_m).norm());
          floor[split].push_back((s.points[k].p_m - ff.truth_m).norm());
          est[split].push_back((ff.estimate_m - ff.truth_m).norm());
        }
      }
    }
  }
  OracleFloorScores::Row* rows[3] = {&f.all, &f.flight, &f.hand};
  for (int i = 0; i < 3; ++i) *rows[i] = {error_stats(raw[i]), error_stats(floor[i]), error_stats(est[i])};
  return f;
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
    s.in_flight.push_back(truth.has("in_flight") && !std::isnan(truth.column("in_flight")[i])
                              ? static_cast<int>(truth.column("in_flight")[i])
                              : -1);
    truth_at[instant_key(t)].push_back({ball, p});
  }
  for (auto& [ball, s] : series) {
    // Sort by time (the file is written in time order; be safe).
    std::vector<std::size_t> idx(s.t.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    const std::vector<double>& times = s.t;  // a structured binding, which clang 14's lambdas cannot capture
    std::sort(idx.begin(), idx.end(), [&times](std::size_t a, std::size_t b) { return times[a] < times[b]; });
    TruthSeries sorted;
    for (std::size_t i : idx)
      sorted.t.push_back(s.t[i]), sorted.p.push_back(s.p[i]), sorted.v.push_back(s.v[i]),
          sorted.in_flight.push_back(s.in_flight[i]);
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
  // Read before the scoring, so that a bad events file fails at once.
  const bool with_floor = !o.events.empty();
  const std::map<int, std::vector<PhaseEvent>> events =
      with_floor ? read_phase_events(o.events) : std::map<int, std::vector<PhaseEvent>>{};
  std::map<int, std::vector<FloorField>> floor_history;  // ball -> its fields with a raw point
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
      // The floor's history: every raw point of this ball, in view or not
      // (a causal estimator has them all); scored where the ratio is.
      if (with_floor && best >= 0 && points.has("raw_x_m") &&
          !std::isnan(points.column("raw_x_m")[static_cast<std::size_t>(best)])) {
        const std::size_t i = static_cast<std::size_t>(best);
        floor_history[ball].push_back({t, vec("raw_x_m", "raw_y_m", "raw_z_m", i), vec("x_m", "y_m", "z_m", i), truth_p,
                                       s.in_flight[static_cast<std::size_t>(s.nearest(t))], view_all});
      }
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
  if (with_floor) {
    OracleFloorOptions fo;
    const double scenario_g = scenario_meta(truth_path, "gravity_m_s2");
    fo.gravity_m_s2 = !std::isnan(o.gravity_m_s2) ? o.gravity_m_s2 : !std::isnan(scenario_g) ? scenario_g : 9.81;
    fo.hand_knot_interval_s = o.hand_knot_interval_s;
    r.oracle_floor = score_oracle_floor(floor_history, series, events, fo);
    const double drag = scenario_meta(truth_path, "drag_per_m");
    r.oracle_floor->drag_per_m = std::isnan(drag) ? 0.0 : drag;
  }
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
  if (oracle_floor) {
    const OracleFloorScores& f = *oracle_floor;
    char model[120];
    if (f.hand_knot_interval_s > 0)
      std::snprintf(model, sizeof model, "cubics joined every %.3f s in a hold", f.hand_knot_interval_s);
    else
      std::snprintf(model, sizeof model, "one cubic per hold");
    std::snprintf(line, sizeof line,
                  "  oracle floor: causal least squares knowing the events (%s, flights under g %.3f m/s^2)\n", model,
                  f.gravity_m_s2);
    os << line;
    os << "    fields with a raw point, mm       n  raw rmse  floor rmse  floor/raw  estimate rmse  estimate/raw\n";
    add_floor_row(os, "all", f.all);
    add_floor_row(os, "in flight", f.flight);
    add_floor_row(os, "in a hand", f.hand);
    std::snprintf(line, sizeof line,
                  "    %d histories, up to %d parameters an axis; %ld fields rank deficient (%ld of them the raw "
                  "point); %d events inconsistent with the phases\n",
                  f.histories, f.max_parameters, f.rank_deficient_fields, f.raw_point_fields, f.inconsistent_events);
    os << line;
    if (f.impacts > 0) {
      std::snprintf(line, sizeof line,
                    "    %d impacts, each a free velocity step: the floor knows their times, not the paddle's law\n",
                    f.impacts);
      os << line;
    }
    // A floor the tracker beats is not one: its model is not the truth's
    // (a recording's hands and flights), or the tracker knows more (the
    // paddle's state and restitution).
    std::string beaten;
    for (const auto& [name, row] : {std::pair{"in flight", &f.flight}, std::pair{"in a hand", &f.hand}})
      if (row->raw.n > 0 && row->floor.rmse > row->estimate.rmse)
        beaten += std::string(beaten.empty() ? "" : " and ") + name;
    if (!beaten.empty())
      os << "    the tracker's estimate is below the floor " << beaten
         << ": no lower bound there (its model is not the truth's, or the tracker knows more)\n";
    if (f.drag_per_m > 0) {
      std::snprintf(line, sizeof line,
                    "    the scenario has air drag (%.4f /m), the floor's flights none: not a floor there\n",
                    f.drag_per_m);
      os << line;
    }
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
  os << "]";
  if (oracle_floor) {
    const OracleFloorScores& f = *oracle_floor;
    os << ", \"oracle_floor\": {";
    const std::pair<const char*, const OracleFloorScores::Row*> rows[] = {
        {"all", &f.all}, {"in_flight", &f.flight}, {"in_hand", &f.hand}};
    for (const auto& [name, row] : rows) {
      os << "\"" << name << "\": {";
      add_stats_json(os, "raw", row->raw);
      add_stats_json(os, "floor", row->floor);
      add_stats_json(os, "estimate", row->estimate, false);
      os << "}, ";
    }
    os << "\"histories\": " << f.histories << ", \"max_parameters\": " << f.max_parameters
       << ", \"rank_deficient_fields\": " << f.rank_deficient_fields << ", \"raw_point_fields\": " << f.raw_point_fields
       << ", \"impacts\": " << f.impacts
       << ", \"inconsistent_events\": " << f.inconsistent_events << ", \"gravity_m_s2\": " << f.gravity_m_s2
       << ", \"hand_knot_interval_s\": " << f.hand_knot_interval_s << ", \"drag_per_m\": " << f.drag_per_m << "}";
  }
  os << "}";
  return os.str();
}

}  // namespace vigil
