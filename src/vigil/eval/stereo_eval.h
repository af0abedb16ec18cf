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
//     paper's figure 3: about 50 mm after 0.5 s out of view).

#include <filesystem>
#include <string>
#include <vector>

#include "vigil/cameras/camera_rig.h"
#include "vigil/eval/error_stats.h"

namespace vigil {

struct StereoEvalOptions {
  double match_radius_m = 0.15;      // a track this close follows the ball
  double min_out_of_view_s = 0.1;    // shorter absences are not re-entries
  double ball_radius_m = 0.035;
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
/// for unreadable files.
StereoEvalResult evaluate_stereo(const CameraRig& rig, const std::filesystem::path& truth,
                                 const std::filesystem::path& tracks, const std::filesystem::path& points,
                                 const StereoEvalOptions& options);

}  // namespace vigil
