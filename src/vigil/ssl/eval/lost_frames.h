// The lost-frame experiment (STOx's TDP 2015, section 5, Fig. 8): how well
// is the ball's position known at instants whose detections were lost?
//
// The "frames" of a capture are its distinct t_capture instants that have a
// ball truth row. For each share p of lost frames and each run r (seed =
// base_seed + r) exactly round(p * n) frames are chosen at random and every
// ball detection of those instants is deleted from every camera's frame
// (robots stay). Then
//   (a) vigil's tracker (a fresh Tracker per run, run_inputs) and
//   (b) the naive baseline "hold the last position" (the mean of the
//       instant's ball detections if any, else the last such mean; nothing
//       before the first detection) and
//   (c) the causal oracle floor "floor" (below): how well a tracker that
//       only uses the past, and foresees all but the kicks and touches it
//       has not seen, could do with the same mask
// are scored at every frame: the 2D distance of the primary ball (the last
// output of the instant counts) to the truth. A frame without any ball
// estimate is "missing": it has no error and is not within 100 mm.
//
// The floor. Most of a tracker's error on lost frames is not its filter's
// fault: a ball kicked (or touched by a robot) while its detections are
// lost cannot be known of until it is seen again. The floor is an oracle
// that knows everything except what it has not seen: at frame i, with j the
// latest frame <= i that was kept and had a ball detection in the inputs
// (none: no estimate, as for the others),
//   - without an event in (j, i], it is the truth at i (error 0): an oracle
//     that knows the ball's motion model exactly, the walls, and every robot
//     touch too small to be an event, is at least as good as any tracker;
//   - otherwise, with e the first event in (j, i], it is the truth at e - 1
//     continued to t_i by its own motion: straight on along its velocity,
//     braking at the truth's own deceleration there (from the speeds at
//     e - 2 and e - 1; none when there is no e - 2 or e - 1 is itself an
//     event, as then the speed change is the event's, not the motion's;
//     never a negative one), stopping when the speed reaches 0.
// An event at frame k is a change of the truth's 2D velocity between frames
// k - 1 and k by more than floor_event_dv_m_s (a kick, a touch: grSim's
// slide braking changes the speed by at most ~0.27 m/s per 60 Hz frame), or
// a jump of its position by more than placement_jump_m (a placement). A
// velocity change within floor_wall_margin_m of a boundary wall, or beyond
// it, is a wall bounce and no event: a tracker can predict it from the
// published geometry (walls at x = +-(field_length / 2 + boundary_width), y
// = +-(field_width / 2 + boundary_width), from the first geometry in the
// inputs, FieldGeometry's defaults without one). "Beyond" because grSim's
// wall stands further out than the published boundary (its referee margin:
// the passes capture's ball bounces at |x| = 6.58 m, 0.28 m past it), and
// vigil learns where a wall stands from its first bounce. The goals' walls
// are ignored: a bounce off them is an event unless within the margin. The
// floor is a bound only in this sense: it is not a tracker (it reads the
// truth), and a tracker could beat it right after an event that it can
// foresee after all: a guessed kick, or a moving ball bouncing off a robot
// it sees (robots are never deleted). vigil models such bounces; the
// simulator's robots bounce the ball by that very law
// (ssl/world/ball_robot_contact.h), and on `vigil sim passes` vigil beats the
// floor there (lost_frames_test.cc). On grSim's passes it stays below vigil
// at every share.
//
// The noisy floor "floor_noisy". The floor knows a kick's whole motion from
// one sighting after it, noise-free; a tracker learns the kick's velocity
// from noisy sightings, and that costs most when a kick is seen once and
// then lost (grSim's vanish_b05). floor_noisy knows what the floor knows
// and more (the instant and point of every kick, from the truth), but not
// the velocity a kick gave the ball: it estimates that from the sightings
// since the kick, as it must (its sightings: the detections within
// kNoisyFloorGate_m of the truth; nearer ones are noise, further ones a
// false ball or a chip's ground projection). Its model is the truth's own
// motion since the kick (braking, wall bounces, touches too small to be
// events) but for an unknown velocity error dv there, growing as dv * (t -
// t_kick); dv is the least-squares fit of the sightings' measurement noise
// n_j (detection minus truth, so the noise the inputs really carry) at
// tau_j = t_j - t_kick: dv = sum tau_j n_j / sum tau_j^2, the velocity then
// capped at the tracker's maximum ball speed (ball_filter.max_speed_m_s):
// one sighting just after a kick divides its noise by a tiny tau. Under
// this model that is the best linear unbiased estimate (Gauss-Markov,
// equal noise per detection), so a tracker without a prior on the kick's
// velocity does no better on average, up to the cap; one with a prior (a
// kick along the kicker's heading, typical kick speeds) can, right after a
// kick. With one sighting 8 ms after a kick and 3 mm noise, dv is ~0.4 m/s
// per axis (1 sigma), and 150 ms of lost frames later the error is ~60 mm.
// Where it is optimistic: a kick whose instant falls on a frame (tau = 0
// for that sighting) leaves dv at 0 until the next sighting, the true
// velocity; and long after a kick it is far below any tracker (it knows
// the kick's point exactly): its median says nothing, its RMSE is made
// where kicks are seen rarely. Until a kick is seen, floor_noisy is the
// floor's continuation plus the previous kick's dv carried on; the
// capture's start counts as a kick. The kick's instant: where the truth's
// straight motions before and after it meet (least squares, clamped to the
// frame interval). It is no strict bound: while a kick is unseen the
// carried dv can shorten the continuation's error as well as lengthen it.
//
// Runs are independent and deterministic: the same inputs, options and seed
// give the same numbers, whatever the thread count.
#pragma once

#include "vigil/core/error_stats.h"
#include "vigil/ssl/eval/ground_truth.h"
#include "vigil/ssl/measurements/field_geometry.h"
#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/world/tracker_options.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vigil {

/// floor_noisy's sightings: the detections within this of the truth.
inline constexpr double kNoisyFloorGate_m = 0.1;  // ~30 sigma of SSL-Vision's 3 mm

struct LostFramesOptions {
  /// Shares of lost frames, each in [0, 1].
  std::vector<double> shares = default_shares();
  int runs = 100;  // the paper averages 100 runs per share
  std::uint64_t base_seed = 1;
  double within_m = 0.1;
  /// A camera frame belongs to the truth row nearest its t_capture when it
  /// is at most this far away (otherwise it belongs to no frame and is never
  /// masked or scored).
  double match_tolerance_s = 0.002;
  /// Placements (the truth ball jumping further than placement_jump_m
  /// between two rows: moved by hand) teleport the ball; when this is > 0,
  /// the frames up to this long after each jump are still masked but not
  /// scored, by either method (0: score every frame, as the paper does).
  double skip_after_placement_s = 0.0;
  double placement_jump_m = 0.3;
  /// The floor's events: a truth velocity change larger than this between
  /// two frames is a kick or a touch no tracker can foresee. 0.5 m/s lies
  /// well above grSim's slide braking (~0.27 m/s per frame at 60 Hz).
  double floor_event_dv_m_s = 0.5;
  /// A velocity change this close to a boundary wall (or beyond it) is a
  /// wall bounce, predictable from the geometry: not an event. It covers the
  /// ball's radius and a frame of a fast ball's travel.
  double floor_wall_margin_m = 0.25;
  /// Worker threads for the runs (1: all in the calling thread; 0: one per
  /// hardware thread). The results do not depend on it.
  int threads = 1;

  /// 0, 0.05, ..., 0.95.
  static std::vector<double> default_shares();
};

enum class LostFramesMethod { kVigil = 0, kHoldLast = 1, kFloor = 2, kFloorNoisy = 3 };
/// "vigil", "hold_last", "floor", "floor_noisy".
const char* method_name(LostFramesMethod m);
/// Every method, in the order of the CSV's rows.
inline constexpr LostFramesMethod kLostFramesMethods[] = {LostFramesMethod::kVigil, LostFramesMethod::kHoldLast,
                                                         LostFramesMethod::kFloor, LostFramesMethod::kFloorNoisy};

/// The member of a per-method holder (a run's scores, a share's summaries)
/// that holds method m.
template <class Holder>
const auto& of_method(const Holder& h, LostFramesMethod m) {
  switch (m) {
    case LostFramesMethod::kVigil: return h.vigil;
    case LostFramesMethod::kHoldLast: return h.baseline;
    case LostFramesMethod::kFloor: return h.floor;
    case LostFramesMethod::kFloorNoisy: break;
  }
  return h.floor_noisy;
}

/// One method in one run.
struct LostFramesRunScore {
  ErrorStats deleted;          // errors on the deleted frames that had an estimate
  ErrorStats all;              // errors on every frame that had an estimate
  std::size_t frames = 0;      // scored frames (all of them, unless placements are skipped)
  std::size_t deleted_frames = 0;  // of the scored frames
  std::size_t missing = 0;          // frames without any ball estimate
  std::size_t missing_deleted = 0;  // of them, deleted frames
  std::size_t within = 0;           // frames with the ball within within_m
  std::size_t within_deleted = 0;
  double within_share() const { return frames ? static_cast<double>(within) / frames : 0.0; }
  double within_deleted_share() const {
    return deleted_frames ? static_cast<double>(within_deleted) / deleted_frames : 0.0;
  }
};

/// Every method in one run.
struct LostFramesRun {
  double share = 0.0;
  std::uint64_t seed = 0;
  std::vector<std::size_t> deleted;  // frame indices, ascending
  LostFramesRunScore vigil, baseline, floor, floor_noisy;
  const LostFramesRunScore& score(LostFramesMethod m) const { return of_method(*this, m); }
};

/// One frame of one run, for plots and diagnosis.
struct LostFramesSeriesRow {
  TimeS t_s = 0;
  bool deleted = false;
  bool scored = true;  // false: skipped after a placement
  Eigen::Vector2d truth_m = Eigen::Vector2d::Zero();
  // false: no ball estimate
  bool vigil_has = false, baseline_has = false, floor_has = false, floor_noisy_has = false;
  Eigen::Vector2d vigil_m = Eigen::Vector2d::Zero(), baseline_m = Eigen::Vector2d::Zero(),
                  floor_m = Eigen::Vector2d::Zero(), floor_noisy_m = Eigen::Vector2d::Zero();
};

/// One method at one share, over the runs. Means over runs; a statistic
/// that is undefined in every run (no deleted frame, no estimate) is NaN.
struct LostFramesSummary {
  int runs = 0;
  double rmse_deleted_m = 0, mean_deleted_m = 0;
  double rmse_all_m = 0, median_all_m = 0, p95_all_m = 0;
  double within_share = 0, within_deleted_share = 0;
  double missing_share = 0;  // of all frames
  // Across-run standard deviations (sample, n - 1; 0 for one run).
  double rmse_all_std_m = 0, rmse_deleted_std_m = 0, mean_deleted_std_m = 0, within_share_std = 0;
};

struct LostFramesShareResult {
  double share = 0.0;
  std::size_t deleted_frames = 0;  // round(share * frames)
  LostFramesSummary vigil, baseline, floor, floor_noisy;
  const LostFramesSummary& summary(LostFramesMethod m) const { return of_method(*this, m); }
};

struct LostFramesResult {
  std::size_t frames = 0;              // n
  std::size_t scored_frames = 0;       // n minus those skipped after placements
  std::size_t placements = 0;          // truth jumps
  std::size_t frames_with_ball = 0;    // frames with at least one ball detection before masking
  std::size_t camera_frames = 0;       // detection packets in the inputs
  std::size_t unmatched_camera_frames = 0;  // packets that belong to no frame
  std::size_t floor_events = 0;        // frames with an event (kicks, touches, placements)
  std::size_t floor_wall_bounces = 0;  // velocity changes at a wall, not counted as events
  bool floor_geometry = false;         // the walls are from the inputs' geometry (else the defaults)
  int runs = 0;
  std::vector<LostFramesShareResult> shares;
  std::vector<LostFramesRun> all_runs;  // share-major, then run
  double wall_s = 0.0;
};

/// progress(done, total): runs finished so far (each run: every method).
using LostFramesProgress = std::function<void(std::size_t done, std::size_t total)>;

class LostFramesExperiment {
 public:
  /// inputs and truth are referenced, not copied: they must outlive the
  /// experiment. Throws std::invalid_argument when the options are out of
  /// range or no camera frame matches a truth row, and the Tracker's
  /// std::invalid_argument for bad tracker_options.
  LostFramesExperiment(const VisionInputs& inputs, const GroundTruth& truth, TrackerOptions tracker_options,
                       LostFramesOptions options = {});

  std::size_t frames() const { return frames_.size(); }
  /// Frames scored (all but those skipped after placements).
  std::size_t scored_frames() const { return scored_frames_; }
  /// t_capture (truth time) of frame i.
  TimeS frame_time(std::size_t i) const { return frames_[i].t_s; }

  /// Exactly round(share * frames()) distinct frame indices, ascending,
  /// drawn with std::mt19937_64(seed) (a portable Fisher-Yates: the same
  /// on every standard library).
  std::vector<std::size_t> choose_deleted(double share, std::uint64_t seed) const;

  /// One run of every method; fills series (one row per frame) if given.
  LostFramesRun run_once(double share, std::uint64_t seed, std::vector<LostFramesSeriesRow>* series = nullptr) const;
  /// One run with these frames deleted instead of a random draw (for tests
  /// and diagnosis): share is their count / frames(), seed 0. Throws
  /// std::invalid_argument for an index >= frames(); repeats are ignored.
  LostFramesRun run_deleted(std::vector<std::size_t> deleted,
                            std::vector<LostFramesSeriesRow>* series = nullptr) const;

  /// The whole experiment: every share times options.runs.
  LostFramesResult run(const LostFramesProgress& progress = {}) const;

  const LostFramesOptions& options() const { return options_; }
  /// The floor's events in the truth (see above), and the velocity changes
  /// at a wall that are not.
  std::size_t floor_events() const { return floor_events_; }
  std::size_t floor_wall_bounces() const { return floor_wall_bounces_; }
  /// Whether there is an event between frames i - 1 and i.
  bool floor_event(std::size_t i) const { return frames_[i].floor_event; }
  /// Whether the floor's walls are from a geometry in the inputs.
  bool floor_geometry() const { return floor_geometry_; }

 private:
  struct Frame {
    TimeS t_s = 0;
    std::size_t truth_index = 0;
    bool scored = true;
    bool floor_event = false;         // an event between the previous frame and this one
    TimeS event_t_s = 0;              // floor_event: when it happened (floor_noisy's kick instant)
    /// Ball detections of its camera frames minus the truth (the measurement
    /// noise floor_noisy must live with); those further than
    /// kNoisyFloorGate_m from the truth are another ball's and left out.
    std::vector<Eigen::Vector2d> noise_m;
    std::vector<std::size_t> inputs;  // indices into inputs_ of its camera frames with balls
  };
  struct Workspace;
  LostFramesRun run_with(Workspace& ws, double share, std::uint64_t seed, std::vector<std::size_t> deleted,
                         std::vector<LostFramesSeriesRow>* series = nullptr) const;
  /// The floor's estimate at frame i when e (<= i) is the first event it has
  /// not seen: the truth at e - 1 continued to t_i.
  Eigen::Vector2d floor_continuation(std::size_t e, std::size_t i) const;
  void find_floor_events(const FieldGeometry& geometry);
  /// has[i]: frame i has an estimate est[i].
  LostFramesRunScore score(const std::vector<Eigen::Vector2d>& est, const std::vector<char>& has,
                           const std::vector<char>& is_deleted) const;

  const std::vector<VisionInput>& inputs_;
  const GroundTruth& truth_;
  TrackerOptions tracker_options_;
  LostFramesOptions options_;
  std::vector<Frame> frames_;              // by t
  std::vector<long> frame_of_packet_;      // per detection packet in input order: frame index or -1
  std::size_t camera_frames_ = 0, unmatched_ = 0, frames_with_ball_ = 0, scored_frames_ = 0, placements_ = 0;
  std::size_t floor_events_ = 0, floor_wall_bounces_ = 0;
  bool floor_geometry_ = false;
};

/// Per-share aggregation of runs (exposed for tests).
LostFramesSummary summarize_runs(const std::vector<const LostFramesRunScore*>& runs);

/// CSV: one row per share and method (vigil, hold_last, floor, floor_noisy,
/// in that order): share,method,runs,rmse_deleted_m,mean_deleted_m,rmse_all_m,
/// median_all_m,p95_all_m,within_100mm,rmse_all_std_m, then the extra
/// columns mean_deleted_std_m,rmse_deleted_std_m,within_100mm_std,
/// within_100mm_deleted,missing_share,deleted_frames,frames. Undefined
/// values are written as "nan".
std::string lost_frames_csv(const LostFramesResult& r);
/// The result (summaries per method name and the capture's counts) as JSON.
std::string lost_frames_json(const LostFramesResult& r, const std::string& capture, int indent = 2);
/// The table the CLI prints: share, vigil/baseline/floor/floor_noisy rmse
/// on deleted frames, the same four within 100 mm, gain (baseline rmse / vigil
/// rmse).
std::string format_lost_frames_table(const LostFramesResult& r);
/// A run's series as CSV: t_s,deleted,scored,truth_x_m,truth_y_m,vigil_x_m,
/// vigil_y_m,vigil_error_m,hold_x_m,hold_y_m,hold_error_m,floor_x_m,
/// floor_y_m,floor_error_m,floor_noisy_x_m,floor_noisy_y_m,
/// floor_noisy_error_m (empty cells: no estimate).
std::string lost_frames_series_csv(const std::vector<LostFramesSeriesRow>& series);

}  // namespace vigil
