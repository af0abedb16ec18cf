// Scores tracker outputs against ground truth: ball and robot position and
// velocity errors, the share of frames whose primary ball is within 100 mm
// of the truth, and false-ball takeovers (the primary jumping far from the
// real ball). One evaluation per instant: when several outputs share a
// t_capture (one per camera packet), the last one counts.
#pragma once

#include "vigil/eval/error_stats.h"
#include "vigil/eval/ground_truth.h"
#include "vigil/world/world_state.h"

#include <optional>
#include <string>
#include <vector>

namespace vigil {

struct EvalOptions {
  double within_m = 0.1;    // "primary ball within 100 mm"
  double takeover_m = 0.5;  // primary this far from the truth: another ball took over
  /// A truth ball that jumps further than this between two frames was
  /// moved by hand (placement). No tracker can know where it went before
  /// seeing it, so the "physical" statistics leave out placement_grace_s
  /// after each jump; the overall ones keep everything.
  double placement_jump_m = 0.3;
  double placement_grace_s = 0.1;
};

struct EvalReport {
  ErrorStats ball_position_m, ball_velocity_m_s;
  ErrorStats ball_position_physical_m;  // without the instants right after placements
  std::size_t placements = 0;
  ErrorStats raw_ball_position_m;  // vision's own detections vs truth
  ErrorStats robot_position_m, robot_velocity_m_s, robot_orientation_rad;
  std::size_t instants = 0;          // evaluated (truth present)
  std::size_t instants_no_ball = 0;  // no ball output at all
  std::size_t instants_within = 0;
  std::size_t takeovers = 0;
  std::size_t robot_samples_missing = 0;  // truth robot with no estimate
  double within_share() const { return instants ? static_cast<double>(instants_within) / instants : 0.0; }
};

class TrackingEvaluator {
 public:
  TrackingEvaluator(const GroundTruth& truth, EvalOptions options = {}) : truth_(truth), options_(options) {}

  void add(const WorldState& world);
  /// A raw ball detection (for the raw-measurement baseline).
  void add_raw_ball(TimeS t, const Eigen::Vector2d& p_m);
  /// Evaluates the last instant still held back.
  EvalReport finish();

  /// Per-instant primary-ball errors, for plots (t, error_m; NaN: no ball).
  const std::vector<std::pair<double, double>>& ball_error_series() const { return series_; }

 private:
  void evaluate(const WorldState& w);
  bool after_placement(long truth_index) const;

  const GroundTruth& truth_;
  EvalOptions options_;
  std::optional<WorldState> held_;
  std::vector<double> ball_p_, ball_p_physical_, ball_v_, raw_p_, robot_p_, robot_v_, robot_a_;
  std::vector<std::pair<double, double>> series_;
  EvalReport report_;
  bool was_far_ = false;
};

/// Prints a report as an aligned table.
std::string format_report(const EvalReport& r);
/// The report as a JSON object (nlohmann), serialised.
std::string report_json(const EvalReport& r, int indent = 2);

}  // namespace vigil
