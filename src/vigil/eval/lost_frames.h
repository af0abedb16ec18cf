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
//       before the first detection)
// are scored at every frame: the 2D distance of the primary ball (the last
// output of the instant counts) to the truth. A frame without any ball
// estimate is "missing": it has no error and is not within 100 mm.
//
// Runs are independent and deterministic: the same inputs, options and seed
// give the same numbers, whatever the thread count.
#pragma once

#include "vigil/eval/error_stats.h"
#include "vigil/eval/ground_truth.h"
#include "vigil/pipeline/log_replay.h"
#include "vigil/world/tracker_options.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace vigil {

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
  /// Worker threads for the runs (1: all in the calling thread; 0: one per
  /// hardware thread). The results do not depend on it.
  int threads = 1;

  /// 0, 0.05, ..., 0.95.
  static std::vector<double> default_shares();
};

enum class LostFramesMethod { kVigil = 0, kHoldLast = 1 };
const char* method_name(LostFramesMethod m);  // "vigil", "hold_last"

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

/// Both methods in one run.
struct LostFramesRun {
  double share = 0.0;
  std::uint64_t seed = 0;
  std::vector<std::size_t> deleted;  // frame indices, ascending
  LostFramesRunScore vigil, baseline;
  const LostFramesRunScore& score(LostFramesMethod m) const { return m == LostFramesMethod::kVigil ? vigil : baseline; }
};

/// One frame of one run, for plots and diagnosis.
struct LostFramesSeriesRow {
  TimeS t_s = 0;
  bool deleted = false;
  bool scored = true;  // false: skipped after a placement
  Eigen::Vector2d truth_m = Eigen::Vector2d::Zero();
  bool vigil_has = false, baseline_has = false;  // false: no ball estimate
  Eigen::Vector2d vigil_m = Eigen::Vector2d::Zero(), baseline_m = Eigen::Vector2d::Zero();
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
  LostFramesSummary vigil, baseline;
  const LostFramesSummary& summary(LostFramesMethod m) const {
    return m == LostFramesMethod::kVigil ? vigil : baseline;
  }
};

struct LostFramesResult {
  std::size_t frames = 0;              // n
  std::size_t scored_frames = 0;       // n minus those skipped after placements
  std::size_t placements = 0;          // truth jumps
  std::size_t frames_with_ball = 0;    // frames with at least one ball detection before masking
  std::size_t camera_frames = 0;       // detection packets in the inputs
  std::size_t unmatched_camera_frames = 0;  // packets that belong to no frame
  int runs = 0;
  std::vector<LostFramesShareResult> shares;
  std::vector<LostFramesRun> all_runs;  // share-major, then run
  double wall_s = 0.0;
};

/// progress(done, total): runs finished so far (each run: both methods).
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

  /// One run of both methods; fills series (one row per frame) if given.
  LostFramesRun run_once(double share, std::uint64_t seed, std::vector<LostFramesSeriesRow>* series = nullptr) const;

  /// The whole experiment: every share times options.runs.
  LostFramesResult run(const LostFramesProgress& progress = {}) const;

  const LostFramesOptions& options() const { return options_; }

 private:
  struct Frame {
    TimeS t_s = 0;
    std::size_t truth_index = 0;
    bool scored = true;
    std::vector<std::size_t> inputs;  // indices into inputs_ of its camera frames with balls
  };
  struct Workspace;
  LostFramesRun run_with(Workspace& ws, double share, std::uint64_t seed,
                         std::vector<LostFramesSeriesRow>* series = nullptr) const;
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
};

/// Per-share aggregation of runs (exposed for tests).
LostFramesSummary summarize_runs(const std::vector<const LostFramesRunScore*>& runs);

/// CSV: share,method,runs,rmse_deleted_m,mean_deleted_m,rmse_all_m,
/// median_all_m,p95_all_m,within_100mm,rmse_all_std_m, then the extra
/// columns mean_deleted_std_m,rmse_deleted_std_m,within_100mm_std,
/// within_100mm_deleted,missing_share,deleted_frames,frames. Undefined
/// values are written as "nan".
std::string lost_frames_csv(const LostFramesResult& r);
/// The result (summaries and the capture's counts) as JSON.
std::string lost_frames_json(const LostFramesResult& r, const std::string& capture, int indent = 2);
/// The table the CLI prints: share, vigil/baseline rmse on deleted frames,
/// vigil/baseline within 100 mm, gain (baseline rmse / vigil rmse).
std::string format_lost_frames_table(const LostFramesResult& r);
/// A run's series as CSV: t_s,deleted,scored,truth_x_m,truth_y_m,vigil_x_m,
/// vigil_y_m,vigil_error_m,hold_x_m,hold_y_m,hold_error_m (empty cells:
/// no estimate).
std::string lost_frames_series_csv(const std::vector<LostFramesSeriesRow>& series);

}  // namespace vigil
