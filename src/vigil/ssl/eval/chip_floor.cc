#include "vigil/ssl/eval/chip_floor.h"

#include "vigil/core/error_stats.h"
#include "vigil/ssl/eval/tracking_eval.h"
#include "vigil/ssl/filters/chip_fit.h"
#include "vigil/ssl/filters/ground_projection.h"
#include "vigil/ssl/world/tracker.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>
#include <utility>

namespace vigil {

std::vector<ChipFlight> find_flights(const GroundTruth& truth, const ChipFloorOptions& o) {
  std::vector<ChipFlight> flights;
  const auto& b = truth.balls;
  // A flight begins at an airborne row moving up whose previous row was on
  // the floor or falling (a bounce between two rows: at 60 Hz a ball that
  // lands fast may never be sampled on the floor), and ends at the next
  // row on the floor or at the next bounce.
  auto on_floor = [&](std::size_t k) { return b[k].p_m.z() <= o.floor_z_m; };
  auto starts = [&](std::size_t k) {
    return k > 0 && !on_floor(k) && b[k].v_m_s.z() > 0.0 && (on_floor(k - 1) || b[k - 1].v_m_s.z() < 0.0);
  };
  std::size_t i = 1;
  while (i < b.size()) {
    if (!starts(i)) {
      ++i;
      continue;
    }
    // Run the first airborne row back along its parabola to the plane:
    // z - r = vz tau + g tau^2 / 2 for the time tau since the launch.
    const double h = std::max(b[i].p_m.z() - o.plane_z_m, 0.0);
    const double vz = b[i].v_m_s.z();
    const double tau = (-vz + std::sqrt(vz * vz + 2.0 * o.gravity_m_s2 * h)) / o.gravity_m_s2;
    std::size_t j = i + 1;
    // The landing row, the next flight's first, a deflection (the ball hit
    // something in the air: its horizontal velocity jumps; the rest of that
    // flight is no parabola from this launch and is not scored), or the end.
    while (j < b.size() && !on_floor(j) && !starts(j) &&
           (b[j].v_m_s - b[j - 1].v_m_s).head<2>().norm() <= o.deflection_m_s)
      ++j;
    const double launch_vz = vz + o.gravity_m_s2 * tau;
    if (launch_vz >= o.min_launch_vz_m_s) {
      ChipFlight f;
      f.t_launch_s = b[i].t_s - tau;
      f.p_launch_m << b[i].p_m.head<2>() - b[i].v_m_s.head<2>() * tau, o.plane_z_m;
      f.launch_vz_m_s = launch_vz;
      f.launch_elevation_deg = std::atan2(launch_vz, b[i].v_m_s.head<2>().norm()) * 180.0 / M_PI;
      f.first_row = i;
      f.instants = static_cast<int>(j - i);
      f.t_end_s = j < b.size() ? b[j].t_s : b.back().t_s;
      flights.push_back(f);
    }
    i = j;
  }
  return flights;
}

namespace {

// Each camera frame's ball detections and its camera's centre, by truth row.
struct RowFrame {
  TimeS t_s = 0.0;
  Eigen::Vector3d p_FC_m = Eigen::Vector3d::Zero();
  const std::vector<BallDetection>* balls = nullptr;
};

// The maximum a-posteriori fit, searched from the linear start and from
// launches at the prior's elevation towards where the ball was seen, at
// speeds from 0.5 to 8 m/s: the lowest chi2 (which includes the priors'
// terms) of those that converge.
BallisticFit best_fit(std::span<const GroundSighting> s, const ChipFlight& f, const ChipFitOptions& fit,
                      double elevation_deg) {
  BallisticFit best = fit_ballistic(s, f.t_launch_s, fit);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const GroundSighting& g : s) mean += g.g_F_m;
  mean /= static_cast<double>(s.size());
  Eigen::Vector2d u = mean - f.p_launch_m.head<2>();
  if (u.norm() < 1e-6) return best;
  u.normalize();
  const double e = elevation_deg * M_PI / 180.0;
  for (double speed = 0.5; speed <= 8.0; speed += 0.5) {
    const Eigen::Vector3d v0(speed * std::cos(e) * u.x(), speed * std::cos(e) * u.y(), speed * std::sin(e));
    const BallisticFit b = fit_ballistic_from_start(s, f.t_launch_s, fit, f.p_launch_m, v0);
    if (b.ok && (!best.ok || b.chi2 < best.chi2)) best = b;
  }
  return best;
}

}  // namespace

ChipFloorResult chip_floor(const VisionInputs& inputs, const GroundTruth& truth, const TrackerOptions& options,
                           const ChipFloorOptions& o) {
  ChipFloorResult r;
  r.flights = find_flights(truth, o);

  // Rows just after a placement (the truth jumping: moved by hand) are left
  // out, as in vigil eval's "without placements" row.
  const EvalOptions eval_options;
  std::vector<char> placed(truth.balls.size(), 0);
  for (std::size_t k = 0; k < truth.balls.size(); ++k)
    placed[k] = after_placement(truth, static_cast<long>(k), eval_options) ? 1 : 0;

  // The tracker's error at every capture instant, as vigil eval scores it,
  // filed under the instant's truth row.
  std::unordered_map<long, std::vector<double>> tracker_errors;  // truth row -> errors (NaN: no ball)
  {
    Tracker tracker(options);
    TrackingEvaluator eval(truth, eval_options);
    run_inputs(inputs.inputs, tracker, [&](const OutputTag&, const WorldState& w) { eval.add(w); });
    eval.finish();
    for (const auto& [t, e] : eval.ball_error_series()) {
      const long k = truth.ball_at(t);
      if (k < 0 || placed[static_cast<std::size_t>(k)]) continue;
      tracker_errors[k].push_back(e);
      if (std::isnan(e)) continue;
      ++r.capture_instants;
      r.capture_tracker_sq_m2 += e * e;
      r.capture_tracker_errors.emplace_back(k, e);
    }
  }

  // Camera frames by truth row, with the centre the geometry gave last
  // (before the first geometry packet: the first one's, as a tracker that
  // waited for it would have).
  std::map<int, Eigen::Vector3d> centres;
  for (const VisionInput& in : inputs.inputs)
    if (in.geometry) {
      for (const CameraCalibration& c : in.geometry->cameras)
        if (c.p_FC_m) centres[c.camera_id] = *c.p_FC_m;
      break;
    }
  std::unordered_map<long, std::vector<RowFrame>> frames_at;
  for (const VisionInput& in : inputs.inputs) {
    if (in.geometry)
      for (const CameraCalibration& c : in.geometry->cameras)
        if (c.p_FC_m) centres[c.camera_id] = *c.p_FC_m;
    if (!in.frame) continue;
    const auto centre = centres.find(in.frame->camera_id);
    const long k = truth.ball_at(in.frame->t_capture_s, o.match_tolerance_s);
    if (k < 0 || centre == centres.end()) {
      ++r.unmatched_frames;
      continue;
    }
    frames_at[k].push_back(RowFrame{in.frame->t_capture_s, centre->second, &in.frame->balls});
  }

  // The launch angle prior: the flights' own spread unless given.
  r.elevation_prior_deg = o.elevation_prior_deg;
  r.elevation_sigma_deg = o.elevation_sigma_deg;
  if (o.elevation_per_flight && r.elevation_sigma_deg < 0.0) r.elevation_sigma_deg = 1.0;
  if (r.elevation_sigma_deg < 0.0 && !r.flights.empty()) {
    std::vector<double> angles;
    for (const ChipFlight& f : r.flights) angles.push_back(f.launch_elevation_deg);
    const MeanStd spread = mean_std(angles);
    r.elevation_prior_deg = spread.mean;
    r.elevation_sigma_deg = spread.std;
  }
  if (r.elevation_sigma_deg < 0.0) r.elevation_sigma_deg = 0.0;

  ChipFitOptions fit;
  fit.elevation_prior_deg = r.elevation_prior_deg;
  fit.elevation_sigma_deg = r.elevation_sigma_deg;
  fit.gravity_m_s2 = o.gravity_m_s2;
  fit.plane_z_m = o.plane_z_m;
  fit.measurement_sigma_m = o.measurement_sigma_m;
  fit.horizontal_decel_m_s2 = o.flight_braking_m_s2;
  fit.z0_prior_sigma_m = 0.0;
  fit.gauss_newton_iterations = 8;

  const auto& rows = truth.balls;
  std::vector<GroundSighting> sightings;
  for (std::size_t fi = 0; fi < r.flights.size(); ++fi) {
    const ChipFlight& f = r.flights[fi];
    fit.launch = LaunchPoint{f.t_launch_s, f.p_launch_m.head<2>(), o.launch_sigma_m, o.launch_sigma_m};
    if (o.elevation_per_flight) fit.elevation_prior_deg = f.launch_elevation_deg;
    sightings.clear();
    // The flight's rows: its first airborne one on.
    auto k = static_cast<long>(f.first_row);
    for (int n = 1; n <= f.instants && k < static_cast<long>(rows.size()); ++n, ++k) {
      const BallTruth& bt = rows[static_cast<std::size_t>(k)];
      if (const auto it = frames_at.find(k); it != frames_at.end()) {
        for (const RowFrame& rf : it->second) {
          const Eigen::Vector2d expected = ground_projection(bt.p_m, rf.p_FC_m, o.plane_z_m);
          const BallDetection* best = nullptr;
          double best_d = o.association_radius_m;
          for (const BallDetection& d : *rf.balls) {
            const double dist = (d.p_F_m - expected).norm();
            if (dist < best_d) best_d = dist, best = &d;
          }
          if (best) sightings.push_back(GroundSighting{rf.t_s, best->p_F_m, rf.p_FC_m});
        }
      }
      if (placed[static_cast<std::size_t>(k)]) continue;
      ChipFloorInstant in;
      in.t_s = bt.t_s;
      in.truth_row = k;
      in.flight = static_cast<int>(fi);
      in.frames_since_launch = n;
      in.sightings = static_cast<int>(sightings.size());
      double sq = 0.0;
      if (const auto te = tracker_errors.find(k); te != tracker_errors.end())
        for (double e : te->second)
          if (!std::isnan(e)) sq += e * e, ++in.tracker_instants;
      in.tracker_error_m = in.tracker_instants > 0 ? std::sqrt(sq / in.tracker_instants)
                                                   : std::numeric_limits<double>::quiet_NaN();
      if (sightings.size() >= 3) {
        const BallisticFit b = best_fit(sightings, f, fit, fit.elevation_prior_deg);
        if (b.ok) {
          in.determined = true;
          in.floor_error_m = (b.position_at(bt.t_s, o.gravity_m_s2) - bt.p_m).head<2>().norm();
        }
      }
      r.instants.push_back(in);
    }
    r.sightings += sightings.size();
  }
  return r;
}

std::string format_chip_floor(const ChipFloorResult& r, const ChipFloorOptions& o) {
  struct Bin {
    std::size_t instants = 0, determined = 0, tracked = 0;
    double floor_sq = 0.0, tracker_sq_same = 0.0, tracker_sq_all = 0.0;
  };
  const int later = o.max_frames_binned + 1;
  std::vector<Bin> bins(static_cast<std::size_t>(later) + 1);
  Bin total;
  double capture_with_floor_sq = r.capture_tracker_sq_m2;
  for (const ChipFloorInstant& in : r.instants) {
    for (Bin* b : {&bins[static_cast<std::size_t>(std::min(in.frames_since_launch, later))], &total}) {
      ++b->instants;
      const bool tracked = !std::isnan(in.tracker_error_m);
      if (tracked) ++b->tracked, b->tracker_sq_all += in.tracker_error_m * in.tracker_error_m;
      if (in.determined && tracked) {
        ++b->determined;
        b->floor_sq += in.floor_error_m * in.floor_error_m;
        b->tracker_sq_same += in.tracker_error_m * in.tracker_error_m;
      }
    }
    // Every capture instant at this row takes the floor's error (the floor
    // at the row's time stands for its instants, a few ms apart).
    if (in.determined && in.tracker_instants > 0)
      capture_with_floor_sq += in.tracker_instants * (in.floor_error_m * in.floor_error_m -
                                                      in.tracker_error_m * in.tracker_error_m);
  }
  auto rms_mm = [](double sq, std::size_t n) { return n ? 1000.0 * std::sqrt(sq / static_cast<double>(n)) : NAN; };
  std::string s = fmt::format(
      "chip floor: {} flights (launch vz >= {:.1f} m/s), {} truth rows in flight, {} sightings ({} camera frames "
      "matching no truth row or camera centre)\n"
      "errors in the field plane, as vigil eval scores them; floor: the flight's parabola fitted to its sightings "
      "so far from the true launch, {}\n",
      r.flights.size(), o.min_launch_vz_m_s, r.instants.size(), r.sightings, r.unmatched_frames,
      r.elevation_sigma_deg <= 0.0 ? std::string("no launch elevation prior")
      : o.elevation_per_flight
          ? fmt::format("launch elevation prior each flight's own true angle +- {:.1f} deg", r.elevation_sigma_deg)
          : fmt::format("launch elevation prior {:.1f} +- {:.1f} deg", r.elevation_prior_deg, r.elevation_sigma_deg));
  s += fmt::format("{:>8} {:>9} {:>11} {:>11} {:>13} {:>11}\n", "frame", "rows", "determined", "floor_mm",
                   "tracker_mm", "tracker_all");
  for (int k = 1; k <= later; ++k) {
    const Bin& b = bins[static_cast<std::size_t>(k)];
    if (b.instants == 0) continue;
    s += fmt::format("{:>8} {:>9} {:>11} {:>11.2f} {:>13.2f} {:>11.2f}\n",
                     k == later ? fmt::format(">{}", o.max_frames_binned) : fmt::format("{}", k), b.instants,
                     b.determined, rms_mm(b.floor_sq, b.determined), rms_mm(b.tracker_sq_same, b.determined),
                     rms_mm(b.tracker_sq_all, b.tracked));
  }
  s += fmt::format("{:>8} {:>9} {:>11} {:>11.2f} {:>13.2f} {:>11.2f}\n", "all", total.instants, total.determined,
                   rms_mm(total.floor_sq, total.determined), rms_mm(total.tracker_sq_same, total.determined),
                   rms_mm(total.tracker_sq_all, total.tracked));
  // The medians, the floor's error standing for every capture instant at a
  // row where it is determined (as in the RMSE).
  std::unordered_map<long, double> floor_at_row;
  for (const ChipFloorInstant& in : r.instants)
    if (in.determined) floor_at_row[in.truth_row] = in.floor_error_m;
  std::vector<double> tracker_e, with_floor_e;
  for (const auto& [row, e] : r.capture_tracker_errors) {
    tracker_e.push_back(e);
    const auto f = floor_at_row.find(row);
    with_floor_e.push_back(f != floor_at_row.end() ? f->second : e);
  }
  s += fmt::format(
      "capture ({} instants): tracker RMSE {:.2f} mm; with the floor in place of the tracker where it is "
      "determined {:.2f} mm\n",
      r.capture_instants, rms_mm(r.capture_tracker_sq_m2, r.capture_instants),
      rms_mm(std::max(capture_with_floor_sq, 0.0), r.capture_instants));
  s += fmt::format("capture medians: tracker {:.2f} mm; with the floor in place {:.2f} mm\n",
                   1000.0 * error_stats(std::move(tracker_e)).median, 1000.0 * error_stats(std::move(with_floor_e)).median);
  return s;
}

}  // namespace vigil
