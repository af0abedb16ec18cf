#include "vigil/stereo/sim/mocap_juggling.h"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string_view>

namespace vigil::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kSeenPhaseSamples = 5;
// What describe() calls a throw rather than a hop (a bounce, a toss).
constexpr double kThrowRise_m = 0.3;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_tabs(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t tab = line.find('\t', start);
    out.push_back(line.substr(start, tab == std::string_view::npos ? std::string_view::npos : tab - start));
    if (tab == std::string_view::npos) break;
    start = tab + 1;
  }
  while (!out.empty() && trim(out.back()).empty()) out.pop_back();  // exports end rows with a tab
  return out;
}

template <typename T>
bool parse(std::string_view s, T* out) {
  s = trim(s);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Least-squares parabola p(t) = p + v (t - t_ref) + a/2 (t - t_ref)^2 through
// samples [i0, i1], per axis at once.
struct Parabola {
  double t_ref = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(), a = Eigen::Vector3d::Zero();
  Eigen::Vector3d at(double t) const {
    const double tau = t - t_ref;
    return p + v * tau + 0.5 * a * tau * tau;
  }
  Eigen::Vector3d velocity(double t) const { return v + a * (t - t_ref); }
};

Parabola fit_parabola(const std::vector<double>& t, const std::vector<Eigen::Vector3d>& p, int i0, int i1) {
  Parabola f;
  f.t_ref = 0.5 * (t[i0] + t[i1]);  // centred times keep the normal equations well conditioned
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d aty = Eigen::Matrix3d::Zero();
  for (int i = i0; i <= i1; ++i) {
    const double tau = t[i] - f.t_ref;
    const Eigen::Vector3d row(1.0, tau, 0.5 * tau * tau);
    ata += row * row.transpose();
    aty += row * p[i].transpose();
  }
  const Eigen::Matrix3d c = ata.ldlt().solve(aty);  // rows: p, v, a
  f.p = c.row(0).transpose();
  f.v = c.row(1).transpose();
  f.a = c.row(2).transpose();
  return f;
}

// The free ball that was last seen nearest to where a new track starts.
int pick_ball(const std::vector<MocapTrack>& tracks, const std::vector<int>& last_track_of_ball, const MocapTrack& fresh) {
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t b = 0; b < last_track_of_ball.size(); ++b) {
    const MocapTrack& last = tracks[last_track_of_ball[b]];
    if (last.t_s.back() >= fresh.t_s.front()) continue;  // still in use
    const double d = (last.p_W.back() - fresh.p_W.front()).norm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(b);
    }
  }
  return best;
}

// The flight of samples i0..i1 of track tr: its ends and the marker's free
// parabola through them (not the spin fit).
MocapFlight flight_between(const MocapTrack& tr, int track_index, int i0, int i1) {
  const std::vector<double>& t = tr.t_s;
  const std::vector<Eigen::Vector3d>& p = tr.p_W;
  const int n = static_cast<int>(t.size());
  const Parabola f = fit_parabola(t, p, i0, i1);
  MocapFlight fl;
  fl.ball = tr.ball;
  fl.track = track_index;
  fl.t0_s = t[i0];
  fl.t1_s = t[i1];
  // A throw is seen when the hand phase before it is (a few samples of
  // it at least); a flight that starts with its track was thrown unseen.
  fl.start_seen = i0 >= kSeenPhaseSamples;
  fl.end_seen = i1 < n - kSeenPhaseSamples;
  fl.samples = i1 - i0 + 1;
  fl.p0_W = f.at(fl.t0_s);
  fl.v0_W = f.velocity(fl.t0_s);
  fl.a_W = f.a;
  double ss = 0.0;
  for (int i = i0; i <= i1; ++i) {
    const double r = (p[i] - f.at(t[i])).norm();
    ss += r * r;
    fl.max_residual_m = std::max(fl.max_residual_m, r);
  }
  fl.rms_residual_m = std::sqrt(ss / fl.samples);
  // The apex: the parabola's vertex when it lies inside the flight.
  double t_apex = f.a.z() < 0.0 ? f.t_ref - f.v.z() / f.a.z() : fl.t0_s;
  t_apex = std::clamp(t_apex, fl.t0_s, fl.t1_s);
  fl.apex_z_m = std::max({f.at(t_apex).z(), f.at(fl.t0_s).z(), f.at(fl.t1_s).z()});
  return fl;
}

std::vector<MocapFlight> find_flights(const MocapTrack& tr, int track_index, const MocapOptions& o) {
  const int n = static_cast<int>(tr.t_s.size());
  std::vector<MocapFlight> out;
  if (n < 9) return out;
  const std::vector<double>& t = tr.t_s;
  const std::vector<Eigen::Vector3d>& p = tr.p_W;
  // 1. Seeds: samples whose local parabola accelerates like a free ball.
  std::vector<char> seed(n, 0);
  for (int i = 0, lo = 0, hi = 0; i < n; ++i) {
    while (t[i] - t[lo] > o.seed_window_s) ++lo;
    while (hi + 1 < n && t[hi + 1] - t[i] <= o.seed_window_s) ++hi;
    if (hi - lo + 1 < 9 || i - lo < 3 || hi - i < 3) continue;
    const Parabola f = fit_parabola(t, p, lo, hi);
    const Eigen::Vector3d free_fall(0.0, 0.0, -o.gravity_m_s2);
    seed[i] = (f.a - free_fall).cwiseAbs().maxCoeff() < o.seed_accel_tol_m_s2;
  }
  // 2. Grow each run of seeds while the parabola still fits.
  std::vector<std::pair<int, int>> spans;
  for (int i = 0; i < n;) {
    if (!seed[i]) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < n && seed[j + 1]) ++j;
    if (t[j] - t[i] >= o.min_seed_s) spans.push_back({i, j});
    i = j + 1;
  }
  // Each end grows by one-step-ahead prediction: a parabola through the
  // last grow_window samples of the flight must predict the next sample.
  // A local fit is blind to drag and to the marker circling a spinning
  // ball (both slow), but a hand's push or catch (tens of m/s^2) leaves it
  // within a few samples.
  const int window = std::max(9, o.grow_window);
  for (auto& [i0, i1] : spans) {
    for (int j = i1 + 1, misses = 0; j < n && misses < 3; ++j) {
      const Parabola f = fit_parabola(t, p, std::max(i0, i1 - window + 1), i1);
      if ((p[j] - f.at(t[j])).norm() < o.grow_tol_m) {
        i1 = j;
        misses = 0;
      } else {
        ++misses;
      }
    }
    for (int j = i0 - 1, misses = 0; j >= 0 && misses < 3; --j) {
      const Parabola f = fit_parabola(t, p, i0, std::min(i1, i0 + window - 1));
      if ((p[j] - f.at(t[j])).norm() < o.grow_tol_m) {
        i0 = j;
        misses = 0;
      } else {
        ++misses;
      }
    }
  }
  // 3. Seeds of one flight grow into each other: merge what overlaps.
  std::sort(spans.begin(), spans.end());
  std::vector<std::pair<int, int>> merged;
  for (const auto& s : spans) {
    if (!merged.empty() && s.first <= merged.back().second + 1)
      merged.back().second = std::max(merged.back().second, s.second);
    else
      merged.push_back(s);
  }
  for (const auto& [i0, i1] : merged)
    if (t[i1] - t[i0] >= o.min_flight_s) out.push_back(flight_between(tr, track_index, i0, i1));
  return out;
}

// One ball's samples, merged from its tracks, with what phase each is in.
struct BallSample {
  double t;
  Eigen::Vector3d p;
  int track;
  int flight;  // index into MocapJuggling::flights, -1 outside flights
};

std::vector<BallSample> ball_samples(const MocapJuggling& m, int ball) {
  std::vector<BallSample> s;
  for (std::size_t k = 0; k < m.tracks.size(); ++k) {
    const MocapTrack& tr = m.tracks[k];
    if (tr.ball != ball) continue;
    for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
      int flight = -1;
      for (std::size_t f = 0; f < m.flights.size(); ++f) {
        const MocapFlight& fl = m.flights[f];
        if (fl.track == static_cast<int>(k) && tr.t_s[i] >= fl.t0_s && tr.t_s[i] <= fl.t1_s) flight = static_cast<int>(f);
      }
      s.push_back({tr.t_s[i], tr.p_W[i], static_cast<int>(k), flight});
    }
  }
  std::stable_sort(s.begin(), s.end(), [](const BallSample& a, const BallSample& b) { return a.t < b.t; });
  return s;
}

bool same_phase(const BallSample& a, const BallSample& b) { return a.track == b.track && a.flight == b.flight; }

// Samples i0..i1 of the track: the flight's first and last.
std::pair<int, int> flight_samples(const MocapTrack& tr, const MocapFlight& f) {
  const auto first = std::lower_bound(tr.t_s.begin(), tr.t_s.end(), f.t0_s);
  const auto last = std::upper_bound(tr.t_s.begin(), tr.t_s.end(), f.t1_s);
  return {static_cast<int>(first - tr.t_s.begin()), static_cast<int>(last - tr.t_s.begin()) - 1};
}

// The spin fit of a flight of track tr. The ends are found to a few samples
// and may hold the hand's push or catch: the circle is fitted to the
// flight's inside, spin_fit_trim_s in from either end.
MarkerSpinFit fit_flight_spin(const MocapTrack& tr, const MocapFlight& f, const MocapOptions& o) {
  const auto [i0, i1] = flight_samples(tr, f);
  int j0 = i0, j1 = i1;
  while (j0 < j1 && tr.t_s[j0] < f.t0_s + o.spin_fit_trim_s) ++j0;
  while (j1 > j0 && tr.t_s[j1] > f.t1_s - o.spin_fit_trim_s) --j1;
  if (j1 - j0 + 1 < 6) j0 = i0, j1 = i1;
  return fit_marker_spin(tr.t_s, tr.p_W, j0, j1, o.gravity_m_s2, o.spin);
}

// Step 4: the ball's centre at each sample. In a flight, the flight's
// gravity parabola (marker_spin.h: the marker's circle and whatever else
// the marker does on the ball's surface is not the centre's); elsewhere the
// marker minus an offset that goes linearly in time from the marker's
// offset at the end of the ball's flight before to that at the start of its
// flight after (constant where only one of them is there, zero for a ball
// that never flies).
//
// The offset at a flight's end is the marker minus the parabola at the
// flight's first (last) sample itself, so that the path has no step at the
// throw or the catch: the circle there and what the circle leaves of the
// marker's path (analyse_mocap_juggling has cut the ends the model misses
// by more than a few times its RMS).
std::vector<Eigen::Vector3d> ball_centres(const MocapJuggling& m, const std::vector<BallSample>& s) {
  // [0]: at the flight's start, [1]: at its end.
  std::vector<std::array<Eigen::Vector3d, 2>> ends(m.flights.size(), {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  for (const BallSample& b : s) {
    if (b.flight < 0) continue;
    const MocapFlight& f = m.flights[b.flight];
    const Eigen::Vector3d off = b.p - f.spin.centre(b.t);
    if (b.t == f.t0_s) ends[b.flight][0] = off;
    if (b.t == f.t1_s) ends[b.flight][1] = off;
  }
  const int ball = s.empty() ? -1 : m.tracks[s.front().track].ball;
  std::vector<Eigen::Vector3d> out(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i].flight >= 0) {
      out[i] = m.flights[s[i].flight].spin.centre(s[i].t);
      continue;
    }
    int before = -1, after = -1;
    for (int k = 0; k < static_cast<int>(m.flights.size()); ++k) {
      const MocapFlight& f = m.flights[k];
      if (f.ball != ball) continue;
      if (f.t1_s <= s[i].t && (before < 0 || f.t1_s > m.flights[before].t1_s)) before = k;
      if (f.t0_s >= s[i].t && (after < 0 || f.t0_s < m.flights[after].t0_s)) after = k;
    }
    Eigen::Vector3d off = Eigen::Vector3d::Zero();
    if (before >= 0 && after >= 0) {
      const double w = (s[i].t - m.flights[before].t1_s) / (m.flights[after].t0_s - m.flights[before].t1_s);
      off = (1.0 - w) * ends[before][1] + w * ends[after][0];
    } else if (before >= 0) {
      off = ends[before][1];
    } else if (after >= 0) {
      off = ends[after][0];
    }
    out[i] = s[i].p - off;
  }
  return out;
}

}  // namespace

QualisysReadResult read_qualisys_tsv(const std::filesystem::path& path) {
  QualisysReadResult r;
  std::ifstream in(path);
  if (!in) {
    r.error = fmt::format("{}: cannot open ({})", path.string(), std::strerror(errno));
    return r;
  }
  auto fail = [&](int line, const std::string& why) {
    r.error = fmt::format("{}:{}: {}", path.string(), line, why);
    return r;
  };
  std::string line;
  int line_no = 0;
  int markers = -1;
  bool columns = false;
  QualisysTsv& d = r.data;
  while (std::getline(in, line)) {
    ++line_no;
    const std::vector<std::string_view> f = split_tabs(line);
    if (f.empty() || trim(f[0]).empty()) continue;
    if (!columns) {
      const std::string_view key = trim(f[0]);
      if (key == "FREQUENCY") {
        if (f.size() < 2 || !parse(f[1], &d.frequency_hz) || !(d.frequency_hz > 0.0))
          return fail(line_no, "FREQUENCY is not a positive number");
      } else if (key == "Frame") {
        if (f.size() < 2 || trim(f[1]) != "Time") return fail(line_no, "the column header does not start with Frame, Time");
        if ((f.size() - 2) % 3 != 0)
          return fail(line_no, fmt::format("{} marker columns are not X/Y/Z triples", f.size() - 2));
        markers = static_cast<int>((f.size() - 2) / 3);
        for (int m = 0; m < markers; ++m) {
          auto ends_with = [](std::string_view s, char c) { return !s.empty() && s.back() == c; };
          std::string_view name = trim(f[2 + 3 * m]);
          if (!ends_with(name, 'X') || !ends_with(trim(f[3 + 3 * m]), 'Y') || !ends_with(trim(f[4 + 3 * m]), 'Z'))
            return fail(line_no, fmt::format("marker {}'s columns are not named '<name> X', '<name> Y', '<name> Z'", m + 1));
          name.remove_suffix(1);
          d.marker_names.emplace_back(trim(name));
        }
        columns = true;
      }
      continue;  // other header keys are not needed
    }
    if (static_cast<int>(f.size()) < 2 + 3 * markers)
      return fail(line_no, fmt::format("{} fields; {} markers need {}", f.size(), markers, 2 + 3 * markers));
    std::int64_t frame = 0;
    double t = 0.0;
    if (!parse(f[0], &frame) || !parse(f[1], &t) || !std::isfinite(t)) return fail(line_no, "bad frame number or time");
    if (!d.t_s.empty() && !(t > d.t_s.back()))
      return fail(line_no, fmt::format("time {} s is not after the previous frame's {} s", t, d.t_s.back()));
    std::vector<Eigen::Vector3d> row(markers);
    for (int m = 0; m < markers; ++m) {
      double xyz[3];
      for (int k = 0; k < 3; ++k)
        if (!parse(f[2 + 3 * m + k], &xyz[k]) || !std::isfinite(xyz[k]))
          return fail(line_no, fmt::format("marker {} ('{}') coordinate {} is not a number", m + 1, d.marker_names[m], "XYZ"[k]));
      // The export writes an unseen marker as exactly 0 0 0.
      const bool unseen = xyz[0] == 0.0 && xyz[1] == 0.0 && xyz[2] == 0.0;
      row[m] = unseen ? Eigen::Vector3d(kNaN, kNaN, kNaN) : Eigen::Vector3d(xyz[0] * 1e-3, xyz[1] * 1e-3, xyz[2] * 1e-3);
    }
    d.frame.push_back(frame);
    d.t_s.push_back(t);
    d.p_W.push_back(std::move(row));
  }
  if (!columns) return fail(line_no, "no column header (a line starting with Frame, Time)");
  if (d.t_s.empty()) return fail(line_no, "no frames after the column header");
  if (d.frequency_hz <= 0.0) {
    // Old exports may lack FREQUENCY: the frame times tell it.
    if (d.t_s.size() < 2) return fail(line_no, "no FREQUENCY and too few frames to infer it");
    d.frequency_hz = (d.t_s.size() - 1) / (d.t_s.back() - d.t_s.front());
  }
  return r;
}

MocapJuggling analyse_mocap_juggling(const QualisysTsv& d, const MocapOptions& o) {
  if (!(o.gate_m > 0.0 && o.gate_accel_m_s2 >= 0.0 && o.max_track_gap_s > 0.0 && o.seed_window_s > 0.0 &&
        o.seed_accel_tol_m_s2 > 0.0 && o.grow_tol_m > 0.0 && o.gravity_m_s2 > 0.0 && o.max_bridge_s >= 0.0 &&
        o.calibration_min_flights >= 1 && o.calibration_min_flight_s > 0.0 && o.spin_fit_trim_s >= 0.0 &&
        o.flight_end_tol_sigmas >= 0.0 && o.flight_end_tol_m > 0.0))
    throw std::invalid_argument(
        "analyse_mocap_juggling: gates, gaps, windows, tolerances, gravity and the calibration's flights must be "
        "positive (the accelerations' gate, the bridge, the spin fit's trim and the end tolerance's sigmas may be "
        "0)");
  if (d.t_s.empty() || d.frequency_hz <= 0.0) throw std::invalid_argument("analyse_mocap_juggling: no frames");
  MocapJuggling m;
  m.frequency_hz = d.frequency_hz;
  m.frames = static_cast<std::int64_t>(d.t_s.size());
  m.duration_s = d.t_s.back();
  std::vector<int> ball_columns;
  for (std::size_t c = 0; c < d.marker_names.size(); ++c) {
    if (d.marker_names[c].empty())
      ball_columns.push_back(static_cast<int>(c));
    else
      m.fixed_markers.push_back(d.marker_names[c]);
  }
  m.ball_markers = static_cast<int>(ball_columns.size());

  // 1. Linking, frame by frame.
  struct Live {
    int track;
    Eigen::Vector3d p, v;
    double t;
  };
  std::vector<Live> live;
  std::vector<Eigen::Vector3d> seen;
  for (std::size_t f = 0; f < d.t_s.size(); ++f) {
    const double t = d.t_s[f];
    seen.clear();
    for (int c : ball_columns)
      if (!d.p_W[f][c].hasNaN()) seen.push_back(d.p_W[f][c]);
    m.sightings += static_cast<std::int64_t>(seen.size());
    if (seen.empty()) ++m.frames_without_ball;
    m.max_balls_in_a_frame = std::max(m.max_balls_in_a_frame, static_cast<int>(seen.size()));
    for (const auto& p : seen) m.ball_box_W.extend(p);
    live.erase(std::remove_if(live.begin(), live.end(), [&](const Live& l) { return t - l.t > o.max_track_gap_s; }),
               live.end());
    struct Pair {
      double d;
      std::size_t live, seen;
    };
    std::vector<Pair> pairs;
    for (std::size_t a = 0; a < live.size(); ++a) {
      const double dt = t - live[a].t;
      const Eigen::Vector3d predicted = live[a].p + live[a].v * dt;
      const double gate = o.gate_m + 0.5 * o.gate_accel_m_s2 * dt * dt;
      for (std::size_t s = 0; s < seen.size(); ++s) {
        const double dist = (seen[s] - predicted).norm();
        if (dist < gate) pairs.push_back({dist, a, s});
      }
    }
    std::stable_sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) { return x.d < y.d; });
    std::vector<char> live_used(live.size(), 0), seen_used(seen.size(), 0);
    for (const Pair& pr : pairs) {
      if (live_used[pr.live] || seen_used[pr.seen]) continue;
      live_used[pr.live] = seen_used[pr.seen] = 1;
      Live& l = live[pr.live];
      l.v = (seen[pr.seen] - l.p) / (t - l.t);
      l.p = seen[pr.seen];
      l.t = t;
      m.tracks[l.track].t_s.push_back(t);
      m.tracks[l.track].p_W.push_back(l.p);
    }
    for (std::size_t s = 0; s < seen.size(); ++s) {
      if (seen_used[s]) continue;
      MocapTrack tr;
      tr.t_s.push_back(t);
      tr.p_W.push_back(seen[s]);
      m.tracks.push_back(std::move(tr));
      live.push_back({static_cast<int>(m.tracks.size()) - 1, seen[s], Eigen::Vector3d::Zero(), t});
    }
  }

  // 2. Ball identities: tracks in order of their start.
  std::vector<int> last_track_of_ball;
  for (std::size_t k = 0; k < m.tracks.size(); ++k) {
    int b = pick_ball(m.tracks, last_track_of_ball, m.tracks[k]);
    if (b < 0) {
      b = static_cast<int>(last_track_of_ball.size());
      last_track_of_ball.push_back(static_cast<int>(k));
    }
    last_track_of_ball[b] = static_cast<int>(k);
    m.tracks[k].ball = b;
  }
  m.balls = static_cast<int>(last_track_of_ball.size());

  // 3. Flights.
  auto find_all_flights = [&] {
    m.flights.clear();
    for (std::size_t k = 0; k < m.tracks.size(); ++k) {
      const auto fl = find_flights(m.tracks[k], static_cast<int>(k), o);
      m.flights.insert(m.flights.end(), fl.begin(), fl.end());
    }
    std::stable_sort(m.flights.begin(), m.flights.end(),
                     [](const MocapFlight& a, const MocapFlight& b) { return a.t0_s < b.t0_s; });
  };
  find_all_flights();
  // The recording against gravity: the flights' own accelerations, each
  // weighted by its precision (samples times duration^4), are the
  // recording's gravity; a recording whose axes are not level, or whose
  // length scale is off, is turned and scaled so that it is -9.81 m/s^2
  // along z, and its flights are found again.
  // Only throws count, and only several of them: a spinning ball's marker
  // bends one flight's fitted acceleration either way (the circle's phase
  // is random), which averages out over many.
  double weight = 0.0;
  int long_flights = 0;
  Eigen::Vector3d g_sum = Eigen::Vector3d::Zero();
  for (const MocapFlight& f : m.flights) {
    if (f.t1_s - f.t0_s < o.calibration_min_flight_s) continue;
    const double w = f.samples * std::pow(f.t1_s - f.t0_s, 4);
    g_sum += w * f.a_W;
    weight += w;
    ++long_flights;
  }
  if (weight > 0.0) m.gravity_found_W = g_sum / weight;
  m.gravity_flights = long_flights;
  if (o.calibrate_gravity && long_flights >= o.calibration_min_flights && m.gravity_found_W.norm() > 0.0) {
    const Eigen::Vector3d down(0.0, 0.0, -1.0);
    m.levelled = Eigen::Quaterniond::FromTwoVectors(m.gravity_found_W.normalized(), down);
    m.scale = o.gravity_m_s2 / m.gravity_found_W.norm();
    const Eigen::Matrix3d sr = m.scale * m.levelled.toRotationMatrix();
    m.ball_box_W.setEmpty();
    for (MocapTrack& tr : m.tracks)
      for (Eigen::Vector3d& p : tr.p_W) m.ball_box_W.extend(p = sr * p);  // every sighting is in a track
    find_all_flights();
  }
  // The spin fits, and the flights' ends where their model says: the
  // one-step predictions of step 3 keep a flight going while the hand is
  // within grow_tol_m of it, 10-15 ms into a gentle lift or catch; the end
  // samples the fitted centre and circle miss by more than
  // max(end_tol_sigmas x the fit's rms, end_tol_m) are the hand's.
  for (MocapFlight& f : m.flights) {
    const MocapTrack& tr = m.tracks[f.track];
    f.spin = fit_flight_spin(tr, f, o);
    auto [i0, i1] = flight_samples(tr, f);
    const double tol = std::max(o.flight_end_tol_sigmas * f.spin.rms_m, o.flight_end_tol_m);
    auto misses = [&](int i) {
      return (tr.p_W[i] - f.spin.centre(tr.t_s[i]) - f.spin.marker_offset(tr.t_s[i])).norm() > tol;
    };
    auto long_enough = [&](int a, int b) { return b - a >= 6 && tr.t_s[b] - tr.t_s[a] >= o.min_flight_s; };
    const int n0 = i0, n1 = i1;
    while (misses(i0) && long_enough(i0 + 1, i1)) ++i0;
    while (misses(i1) && long_enough(i0, i1 - 1)) --i1;
    if (i0 != n0 || i1 != n1) {
      // A throw or catch the track did not show is not seen because the
      // hand's samples were cut off the flight.
      const bool start_seen = f.start_seen, end_seen = f.end_seen;
      f = flight_between(tr, f.track, i0, i1);
      f.start_seen = f.start_seen && start_seen;
      f.end_seen = f.end_seen && end_seen;
      f.spin = fit_flight_spin(tr, f, o);
    }
  }

  // Gaps: what the truth will bridge and what it loses.
  const double frame_s = 1.0 / d.frequency_hz;
  for (int b = 0; b < m.balls; ++b) {
    const std::vector<BallSample> s = ball_samples(m, b);
    if (s.empty()) continue;
    if (s.front().t - d.t_s.front() > 1.5 * frame_s) m.gaps.push_back({b, d.t_s.front(), s.front().t, false, false});
    for (std::size_t i = 0; i + 1 < s.size(); ++i) {
      const double dt = s[i + 1].t - s[i].t;
      if (dt <= 1.5 * frame_s) continue;
      const bool in_flight = s[i].flight >= 0 && s[i].flight == s[i + 1].flight;
      m.gaps.push_back({b, s[i].t, s[i + 1].t, in_flight, in_flight || dt <= o.max_bridge_s});
    }
    if (d.t_s.back() - s.back().t > 1.5 * frame_s) m.gaps.push_back({b, s.back().t, d.t_s.back(), false, false});
  }
  return m;
}

JuggleScenario mocap_scenario(const MocapJuggling& m, const MocapOptions& o, double ball_radius_m, double duration_s) {
  const double duration = duration_s > 0.0 ? std::min(duration_s, m.duration_s) : m.duration_s;
  const double frame_s = 1.0 / m.frequency_hz;
  const double t_begin = -1.0, t_end = m.duration_s + 1.0;  // covers exposures at both ends
  std::vector<std::vector<TrajectorySegment>> segments(m.balls);
  for (int b = 0; b < m.balls; ++b) {
    std::vector<BallSample> s = ball_samples(m, b);
    std::vector<TrajectorySegment>& segs = segments[b];
    auto lost = [&](double t0, double t1) {
      TrajectorySegment g;
      g.kind = SegmentKind::kLost;
      g.t0_s = t0;
      g.t1_s = t1;
      segs.push_back(g);
    };
    if (s.empty()) {
      lost(t_begin, t_end);
      continue;
    }
    // Step 4: the samples become the ball's centre.
    if (o.ball_centre) {
      const std::vector<Eigen::Vector3d> centres = ball_centres(m, s);
      for (std::size_t i = 0; i < s.size(); ++i) s[i].p = centres[i];
    }
    // Knot velocities: the derivative at the sample of a parabola through
    // the samples of the same phase within 5.5 frames (18 ms at 300 Hz). It
    // averages the marker noise without reaching across a throw or a catch,
    // and is exact for a free flight even at a gap's edge, where the window
    // is one-sided (a straight line's slope would be off by g times the
    // window's mean offset). Too few samples: a line, or rest.
    std::vector<Knot> knots(s.size());
    std::vector<double> wt;
    std::vector<Eigen::Vector3d> wp;
    for (std::size_t i = 0; i < s.size(); ++i) {
      wt.clear();
      wp.clear();
      for (std::size_t j = i > 5 ? i - 5 : 0; j < std::min(s.size(), i + 6); ++j) {
        if (!same_phase(s[i], s[j]) || std::abs(s[j].t - s[i].t) > 5.5 * frame_s) continue;
        wt.push_back(s[j].t);
        wp.push_back(s[j].p);
      }
      knots[i].t_s = s[i].t;
      knots[i].p_WB = s[i].p;
      const int last = static_cast<int>(wt.size()) - 1;
      if (o.ball_centre && s[i].flight >= 0) {
        knots[i].v_WB = m.flights[s[i].flight].spin.velocity(s[i].t);
      } else if (wt.size() >= 5) {
        knots[i].v_WB = fit_parabola(wt, wp, 0, last).velocity(s[i].t);
      } else if (wt.size() >= 2) {
        knots[i].v_WB = (wp[last] - wp[0]) / (wt[last] - wt[0]);
      }
    }
    if (s.front().t > t_begin) lost(t_begin, s.front().t);
    // Walk the sample intervals, grouping runs of one kind into a segment.
    auto kind_of = [&](std::size_t i) {
      const double dt = s[i + 1].t - s[i].t;
      if (s[i].flight >= 0 && s[i].flight == s[i + 1].flight) return SegmentKind::kFlight;
      if (dt <= 1.5 * frame_s || dt <= o.max_bridge_s) return SegmentKind::kHand;
      return SegmentKind::kLost;
    };
    if (s.size() == 1) {
      TrajectorySegment one;
      one.kind = SegmentKind::kHand;
      one.t0_s = s[0].t;
      one.t1_s = s[0].t + frame_s;
      one.knots = {knots[0], Knot{one.t1_s, knots[0].p_WB, Eigen::Vector3d::Zero()}};
      segs.push_back(one);
    }
    for (std::size_t i = 0; i + 1 < s.size();) {
      const SegmentKind kind = kind_of(i);
      std::size_t j = i + 1;
      while (j + 1 < s.size() && kind_of(j) == kind) ++j;
      if (kind == SegmentKind::kLost) {
        lost(s[i].t, s[j].t);
      } else {
        TrajectorySegment seg;
        seg.kind = kind;
        seg.t0_s = s[i].t;
        seg.t1_s = s[j].t;
        seg.knots.assign(knots.begin() + static_cast<std::ptrdiff_t>(i), knots.begin() + static_cast<std::ptrdiff_t>(j) + 1);
        segs.push_back(std::move(seg));
      }
      i = j;
    }
    if (segs.back().t1_s < t_end) lost(segs.back().t1_s, t_end);
  }
  std::vector<HandEvent> events;
  for (const MocapFlight& f : m.flights) {
    // The ball's state at the throw and the catch: the centre's gravity
    // parabola, or the marker's free one.
    auto state = [&](double t) -> std::pair<Eigen::Vector3d, Eigen::Vector3d> {
      if (o.ball_centre) return {f.spin.centre(t), f.spin.velocity(t)};
      const double T = t - f.t0_s;
      return {f.p0_W + f.v0_W * T + 0.5 * f.a_W * T * T, f.v0_W + f.a_W * T};
    };
    if (f.start_seen) {
      const auto [p, v] = state(f.t0_s);
      events.push_back({f.t0_s, f.ball, -1, HandEventKind::kThrow, p, v});
    }
    if (f.end_seen) {
      const auto [p, v] = state(f.t1_s);
      events.push_back({f.t1_s, f.ball, -1, HandEventKind::kCatch, p, v});
    }
  }
  return JuggleScenario("mocap", duration, ball_radius_m, std::move(segments), {}, std::move(events));
}

std::string describe(const MocapJuggling& m) {
  std::string out = fmt::format(
      "motion capture: {:.0f} Hz, {} frames ({:.2f} s); {} unlabelled ball marker columns, {} fixed markers\n", m.frequency_hz,
      m.frames, m.duration_s, m.ball_markers, m.fixed_markers.size());
  out += fmt::format("  {} ball sightings; {} frames ({:.1f} %) see no ball; at most {} ball(s) in one frame\n", m.sightings,
                     m.frames_without_ball, 100.0 * m.frames_without_ball / std::max<std::int64_t>(1, m.frames),
                     m.max_balls_in_a_frame);
  if (m.gravity_found_W.norm() > 0.0) {
    const Eigen::Vector3d& g = m.gravity_found_W;
    out += fmt::format("  {} flights fall at ({:.3f}, {:.3f}, {:.3f}) m/s^2 ({:.3f}, {:.2f} deg off -z) in the recording's axes",
                       m.gravity_flights, g.x(), g.y(), g.z(), g.norm(),
                       std::acos(std::clamp(-g.z() / g.norm(), -1.0, 1.0)) * 180.0 / M_PI);
    out += m.scale != 1.0 ? fmt::format("; turned by {:.2f} deg and scaled by {:.4f} to gravity\n",
                                        2.0 * std::acos(std::clamp(std::abs(m.levelled.w()), 0.0, 1.0)) * 180.0 / M_PI, m.scale)
                          : std::string("\n");
  }
  int throws = 0;
  for (const MocapFlight& f : m.flights) throws += f.apex_z_m - f.p0_W.z() >= kThrowRise_m;
  out += fmt::format("  {} tracks, explained by {} ball(s); {} free flights: {} throws (rising {} m or more), {} hops\n",
                     m.tracks.size(), m.balls, m.flights.size(), throws, kThrowRise_m, m.flights.size() - throws);
  for (const MocapFlight& f : m.flights) {
    out += fmt::format("    ball {}: {:7.3f}-{:7.3f} s ({:.3f} s), apex z {:.3f} m, fitted a_z {:.2f} m/s^2, rms {:.1f} mm, throw {}, catch {}\n",
                       f.ball, f.t0_s, f.t1_s, f.t1_s - f.t0_s, f.apex_z_m, f.a_W.z(), 1e3 * f.rms_residual_m,
                       f.start_seen ? "seen" : "not seen", f.end_seen ? "seen" : "not seen");
    const MarkerSpinFit& sp = f.spin;
    if (sp.spinning)
      out += fmt::format("      marker circles the centre: {:.1f} rad/s, {:.1f} mm; gravity parabola rms {:.2f} mm, with the circle {:.2f} mm\n",
                         sp.spin_rad_s, 1e3 * sp.radius_m, 1e3 * sp.parabola_rms_m, 1e3 * sp.rms_m);
    else
      out += fmt::format("      no spin the flight can show; gravity parabola rms {:.2f} mm\n", 1e3 * sp.parabola_rms_m);
  }
  double lost_s = 0.0, bridged_s = 0.0;
  int bridged = 0, in_flight = 0;
  for (const MocapGap& g : m.gaps) {
    (g.bridged ? bridged_s : lost_s) += g.t1_s - g.t0_s;
    bridged += g.bridged;
    in_flight += g.in_flight;
  }
  out += fmt::format("  {} gaps: {} bridged ({} in flight, {:.3f} s), {} lost ({:.2f} s)\n", m.gaps.size(), bridged, in_flight,
                     bridged_s, m.gaps.size() - bridged, lost_s);
  return out;
}

}  // namespace vigil::sim
