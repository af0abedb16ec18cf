// Scores what a live tracker published against the truth, at each frame's
// own timestamp: the ball's error, whether timestamps go forward, how far
// past the newest data each frame was predicted against how far it should
// have been, and how many frames a kick takes to show.
//
// "Should have been" is an oracle clock: the lower envelope of (send time -
// t_capture) over the whole run, fitted in hindsight, maps the moment a
// frame was received onto the vision clock. A tracker that knew the vision
// clock exactly would stamp each frame with that time.
//
// Core code: no clock, no I/O; the harness (vigil eval --live) gives the
// times it measured.
#pragma once

#include "vigil/core/error_stats.h"
#include "vigil/ssl/eval/ground_truth.h"
#include "vigil/ssl/pipeline/clock_model.h"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace vigil {

/// A vision packet as the harness sent it.
struct SentPacket {
  double send_s = 0.0;       // the harness's clock
  double t_capture_s = 0.0;  // vision's clock, in the packet
};

/// A tracked frame as the harness received it.
struct PublishedFrame {
  double receive_s = 0.0;  // the harness's clock
  double t_s = 0.0;        // the frame's timestamp (vision's clock)
  bool has_ball = false;
  Eigen::Vector3d ball_p_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d ball_v_m_s = Eigen::Vector3d::Zero();
};

struct LiveEvalOptions {
  double placement_jump_m = 0.3;   // a truth ball jumping this far was put down by hand...
  double placement_grace_s = 0.1;  // ...and this long after is left out of `ball_physical_m`
  double max_truth_gap_s = 0.05;   // truth rows further apart are not interpolated across
  double kick_dv_m_s = 1.0;        // a truth speed-up this large between rows is a kick
  double kick_speed_share = 0.6;   // a frame shows the kick: speed at least this share of the truth's...
  double kick_angle_rad = 0.35;    // ...and its direction within this angle (20 degrees)
  double kick_window_s = 0.5;      // a kick not shown within this long is counted as never shown
};

/// How long kicks take to show: a truth speed-up of kick_dv_m_s between two
/// rows is a kick; the first packet captured at the later row or after it
/// is its first sighting; a frame shows
/// it when its ball goes the new way at the new speed.
struct KickLags {
  std::size_t kicks = 0;
  std::size_t never_shown = 0;     // within kick_window_s
  ErrorStats frames;               // frames received after the sighting was sent before one shows it (0: the first)
  ErrorStats s;                    // from the sighting's send to the showing frame's receipt
  /// Per kick: its time, and the receipt of its first sighting's send.
  std::vector<std::pair<double, double>> sightings;
};

/// sent in send order, frames in receive order.
KickLags score_kicks(const GroundTruth& truth, const std::vector<SentPacket>& sent,
                     const std::vector<PublishedFrame>& frames, const LiveEvalOptions& options = {});

struct LiveEvalReport {
  std::size_t frames = 0;         // published
  std::size_t frames_scored = 0;  // with truth at their timestamp
  std::size_t frames_no_ball = 0;  // of those, no ball published
  ErrorStats ball_m;               // every scored frame with a ball
  ErrorStats ball_physical_m;      // placements left out
  std::vector<std::pair<double, double>> ball_series;  // (t, error_m) per scored frame; NaN: no ball
  std::size_t timestamps_not_increasing = 0;
  double largest_step_back_s = 0.0;
  ErrorStats clock_error_s;  // |timestamp - oracle clock at receipt|
  ErrorStats horizon_s;      // timestamp - newest t_capture sent before receipt
  ErrorStats true_horizon_s;  // oracle clock at receipt - newest t_capture sent before receipt
  double oracle_drift = 0.0;  // the vision clock's drift against the harness's (0.02: 2 % slow)
  /// Placements left out, and the frames no tracker could have got right:
  /// stamped after a kick but received before the kick's first sighting
  /// was sent. Replay is scored only at capture times, where every kick
  /// already shows: this is the figure to hold against replay's.
  ErrorStats ball_observable_m;
  std::size_t frames_before_sighting = 0;
  KickLags kicks;
};

/// The oracle: at each receive time, the lower envelope of (send time -
/// t_capture) of the packets sent within a few seconds either side of it,
/// fitted in hindsight, so that a drift that changes over the run is
/// followed.
class OracleClock {
 public:
  explicit OracleClock(const std::vector<SentPacket>& sent);
  bool empty() const { return points_.empty(); }
  /// Vision's clock at receive time r (not empty() first).
  double at(double r);
  /// The drift over the whole run.
  double drift();

 private:
  std::vector<ClockPoint> points_, hull_;
  ClockModelOptions options_;
};

/// The truth ball at t, linear between the rows around it; nothing at a
/// placement (rows further apart than placement_jump_m) or a gap.
std::optional<BallTruth> truth_ball_at(const GroundTruth& truth, double t, const LiveEvalOptions& options = {});

/// Ball errors only, for any states at any times (replay's, for one).
struct BallErrors {
  ErrorStats all_m, physical_m;
  std::size_t scored = 0, no_ball = 0;
  std::vector<std::pair<double, double>> series;  // (t, error_m) per scored frame; NaN: no ball
};
BallErrors score_ball_errors(const GroundTruth& truth, const std::vector<PublishedFrame>& frames,
                             const LiveEvalOptions& options = {});

/// sent in send order, frames in receive order.
LiveEvalReport score_live(const GroundTruth& truth, const std::vector<SentPacket>& sent,
                          const std::vector<PublishedFrame>& frames, const LiveEvalOptions& options = {});

}  // namespace vigil
