#pragma once
// Scores the juggling sensor against the truth of a rendered scenario:
//   - the 1 kHz output (what the robot gets, latency included) against the
//     truth at the same instant, in view and out of view;
//   - at each field, the raw triangulation of the window centroids, the
//     observer's estimate after the update, and its prediction before it
//     (what placed the windows), all in view; true balls and track points
//     are paired one to one, nearest first, so that a ball without a track
//     of its own is not scored with another ball's;
//   - identities: a swap is a track that moves from one true ball to
//     another; a break is a true ball that changes track (it was lost and
//     found again under a new id);
//   - losses: output instants with a ball in view of every camera but no
//     track on it;
//   - re-entries after flights out of view: how many fields until the ball
//     was measured again, and the prediction's 3D error at that field (the
//     paper's figure 3: about 50 mm after 0.5 s out of view);
//   - with the scenario's events, the oracle floor (stereo/eval/oracle_floor.h) on
//     the fields the estimate / raw ratio scores: what a causal estimator
//     that knew the catches, throws and impacts could reach there.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "vigil/stereo/cameras/camera_rig.h"
#include "vigil/core/error_stats.h"

namespace vigil {

struct StereoEvalOptions {
  double match_radius_m = 0.15;      // a track this close follows the ball
  double min_out_of_view_s = 0.1;    // shorter absences are not re-entries
  double ball_radius_m = 0.035;
  /// `vigil sim juggle`'s events.csv (t_s,ball_id,kind,... with kind throw,
  /// catch or impact); with points, adds the oracle floor. Empty: none.
  std::filesystem::path events;
  /// The floor's gravity; NaN: the scenario's (gravity_m_s2 in meta.yaml
  /// beside the truth), else 9.81.
  double gravity_m_s2 = NAN;
  double hand_knot_interval_s = 0.0;  // the floor's holds: 0, one cubic each
};

/// The oracle floor beside the raw triangulation and the tracker's estimate
/// on the same fields (in view, a confirmed point with a raw triangulation),
/// all of them and split by the truth's in_flight.
struct OracleFloorScores {
  struct Row {
    ErrorStats raw, floor, estimate;
  };
  Row all, flight, hand;
  /// Histories fitted: one per ball, and one more each time a ball comes
  /// back after an absence from the truth (a recording's lost stretch: its
  /// motion there is unknown, so the fit starts again).
  int histories = 0;
  int max_parameters = 0;       // per axis, in the largest fit
  long rank_deficient_fields = 0;  // scored fields fitted before every parameter was determined
  long raw_point_fields = 0;       // of them, those whose floor is the raw point itself
  int inconsistent_events = 0;     // events that did not change the phase
  int impacts = 0;                 // paddle impacts: a free velocity step each
  double gravity_m_s2 = 0.0;
  double hand_knot_interval_s = 0.0;
  double drag_per_m = 0.0;  // the scenario's (meta.yaml); the floor has none
};

struct Reentry {
  int ball = 0;
  double t_back_s = 0.0;        // first field time back in view
  double out_of_view_s = 0.0;
  int fields_to_measure = -1;   // 0: measured in the first field back; -1: never
  double prediction_error_m = NAN;  // at the first field back
  double estimate_error_m = NAN;    // after that field's update
};

struct StereoEvalResult {
  ErrorStats output_in_view, output_out_of_view;  // 1 kHz output, metres
  ErrorStats raw_in_view, estimate_in_view, prediction_in_view;  // at fields
  long instants_in_view = 0, matched_in_view = 0;
  long instants_out_of_view = 0, matched_out_of_view = 0;
  int identity_swaps = 0, track_breaks = 0;
  std::vector<Reentry> reentries;
  std::optional<OracleFloorScores> oracle_floor;  // with options.events
  double estimate_over_raw() const { return raw_in_view.rmse > 0 ? estimate_in_view.rmse / raw_in_view.rmse : NAN; }
  double lost_share_in_view() const {
    return instants_in_view ? 1.0 - static_cast<double>(matched_in_view) / instants_in_view : 0.0;
  }
  std::string table() const;
  std::string json() const;
};

/// truth: DIR/truth_1khz.csv (t_s,ball_id,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s
/// [,in_flight]); tracks: `vigil stereo --out`; points: `vigil stereo
/// --points` (empty path: no field-level scores). Throws std::runtime_error
/// for unreadable files (the events file too, naming its line).
StereoEvalResult evaluate_stereo(const CameraRig& rig, const std::filesystem::path& truth,
                                 const std::filesystem::path& tracks, const std::filesystem::path& points,
                                 const StereoEvalOptions& options);

}  // namespace vigil
