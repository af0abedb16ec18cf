// Scores tracker outputs against ground truth: ball and robot position and
// velocity errors, the share of frames whose primary ball is within 100 mm
// of the truth, false-ball takeovers (the primary jumping far from the
// real ball), how continuous the primary ball track is, how long the ball
// stays lost, and whether robot identities stay on their robots. One
// evaluation per instant: when several outputs share a t_capture (one per
// camera packet), the last one counts. docs/outputs.md defines every
// figure.
#pragma once

#include "vigil/core/error_stats.h"
#include "vigil/ssl/eval/ground_truth.h"
#include "vigil/ssl/world/world_state.h"

#include <map>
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
  /// An estimate this close to a true robot sits on it (the radius of an
  /// SSL robot, at most 90 mm): used to tell an estimate that moved onto
  /// another robot from one that is merely inaccurate.
  double robot_on_m = 0.09;
};

/// Breaks of the primary ball track between consecutive instants whose
/// truth ball moved continuously (no placement between or just before them).
struct BallContinuity {
  std::size_t id_changes = 0;  // a ball before and after, with another track_id
  std::size_t dropouts = 0;    // a ball before, none after
  double continuous_s = 0.0;   // the time those pairs of instants span
  std::size_t breaks() const { return id_changes + dropouts; }
  /// Breaks per minute of continuous truth (0 when none was covered).
  double breaks_per_minute() const { return continuous_s > 0 ? 60.0 * static_cast<double>(breaks()) / continuous_s : 0.0; }
};

/// Losses of the ball: from an instant whose primary is absent or further
/// than within_m from the truth, after one where it was within, to the next
/// instant where it is within again. The first acquisition is not a loss.
struct Reacquisition {
  ErrorStats all_s;                 // durations of the losses that ended
  ErrorStats without_placements_s;  // of those, the ones that did not begin at a placement
  std::size_t losses = 0;           // begun, including those never recovered
  std::size_t at_placements = 0;    // begun within placement_grace_s after a placement
  std::size_t unrecovered = 0;      // still lost at the last instant
  double first_within_s = -1.0;     // from the first evaluated instant; -1: never within
};

/// Robot identities. SSL-Vision names each robot by the team and id of its
/// pattern and the tracker keeps that name, so the estimate for (team, id)
/// is compared with the true robot (team, id).
struct RobotIdentity {
  std::size_t samples = 0;           // true robot with an estimate of its (team, id)
  /// The estimate is further than robot_on_m from its own robot and within
  /// robot_on_m of another true robot: it follows the wrong robot.
  std::size_t samples_on_other = 0;
  /// Instants at which an estimate starts sitting on another robot.
  std::size_t switches = 0;
  /// The estimate of (team, id) vanishes while the true robot is still there.
  std::size_t breaks = 0;
  /// Estimates whose (team, id) has no true robot at that instant.
  std::size_t phantom_samples = 0;
  double robot_s = 0.0;  // summed over true robots, the time between consecutive instants they appear in
  double breaks_per_robot_minute() const { return robot_s > 0 ? 60.0 * static_cast<double>(breaks) / robot_s : 0.0; }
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
  BallContinuity continuity;
  Reacquisition reacquisition;
  RobotIdentity robot_identity;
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
  void evaluate_ball_tracks(const WorldState& w, long truth_index, double error_m);
  void evaluate_robots(const WorldState& w);
  bool after_placement(long truth_index) const;

  const GroundTruth& truth_;
  EvalOptions options_;
  std::optional<WorldState> held_;
  std::vector<double> ball_p_, ball_p_physical_, ball_v_, raw_p_, robot_p_, robot_v_, robot_a_;
  std::vector<std::pair<double, double>> series_;
  EvalReport report_;
  bool was_far_ = false;

  // The previous evaluated instant, for the continuity and loss figures.
  struct BallInstant {
    TimeS t_s = 0;
    long truth_index = -1;
    bool has_ball = false;
    std::uint32_t track_id = 0;
  };
  std::optional<BallInstant> prev_ball_;
  std::optional<TimeS> t_first_;
  bool acquired_ = false, lost_ = false, loss_at_placement_ = false;
  TimeS t_loss_ = 0;
  std::vector<double> reacquire_, reacquire_physical_;

  // Per true robot (team, id): what the previous instant with robot truth showed.
  struct RobotInstant {
    TimeS t_s = 0;
    bool has_estimate = false, on_other = false;
  };
  std::map<std::pair<int, int>, RobotInstant> prev_robot_;
};

/// Whether truth row k lies within options.placement_grace_s after a
/// placement (a jump of the truth ball by more than placement_jump_m
/// between two rows): the rows the "without placements" figures leave out.
bool after_placement(const GroundTruth& truth, long k, const EvalOptions& options);

/// Prints a report as an aligned table.
std::string format_report(const EvalReport& r);
/// The report as a JSON object (nlohmann), serialised.
std::string report_json(const EvalReport& r, int indent = 2);

}  // namespace vigil
