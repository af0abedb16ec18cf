// The juggling sensor's world: every ball seen by a calibrated rig, tracked
// through attention windows (paper 000, sections 3 and 4).
//
// One field (a set of images captured together) goes through named stages:
//   1. impacts   reported impacts up to the field's time change velocities
//   2. predict   each track's state at the field's (mid-exposure) time
//   3. place     one window per track and camera, centred on the projection
//                of the prediction, sized by its covariance (window_manager)
//   4. measure   moments and ballness inside the windows only; a window that
//                cut its ball is placed again on the cut blob (second look),
//                and a ball entering or leaving the view cut by the image
//                border is measured from its visible part (edge_cut_ball)
//   5. update    an extended Kalman update per camera with a valid centroid,
//                behind a chi-squared gate; a flying ball whose every
//                measurement fails the gate has been hit: an impact is
//                assumed halfway since the last field and the update retried
//   6. search    a full-frame search for blobs outside all windows, when a
//                ball is missing or lost, and every search_interval fields;
//                blobs are paired across cameras by triangulation, re-identify
//                lost tracks first, else start tentative tracks
//   7. prune     tracks lost in view go to "coasting" (kept for re-
//                identification, not output); old coasting tracks end
// The world can be asked for its state at any time: state_at(t) extrapolates
// every output track (the paper's latency compensation to 1 kHz).
//
// No I/O and no clock: images come in as views, times as numbers.
#pragma once

#include "vigil/stereo/attention/full_frame_search.h"
#include "vigil/stereo/attention/window_manager.h"
#include "vigil/stereo/cameras/camera_rig.h"
#include "vigil/stereo/filters/ballistic_filter.h"
#include "vigil/stereo/filters/impact_law_estimator.h"

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vigil {

struct StereoTrackerOptions {
  /// The observer. Juggled balls are caught, carried and rest in hands: the
  /// held mode (an IMM of flight and hand, BallisticFilterOptions::held)
  /// keeps their identity there instead of losing the ballistic track. The
  /// quiet flight mode averages a ball that obeys the model over its whole
  /// flight and through its impacts, while the ordinary flight model keeps
  /// room for real balls' spin and drag.
  BallisticFilterOptions flight = [] {
    BallisticFilterOptions f;
    f.held.enabled = true;
    f.quiet.enabled = true;
    return f;
  }();
  /// Thresholds sit between the background and the ball's unlit side: a
  /// higher one cuts the shaded rim and biases the centroid towards the light.
  /// The support threshold (just above the background's noise) gives the
  /// sub-pixel centroid without the lamp lean (subpixel_centroid.h): with
  /// the observer averaging it down, the estimate is 0.59 mm on `two`
  /// against 1.11 mm with the binary centroid (docs/results.md).
  WindowOptions windows = [] {
    WindowOptions w;
    w.threshold = 40;
    w.support_threshold = 24;
    return w;
  }();
  BlobSearchOptions search = [] {
    BlobSearchOptions b;
    b.threshold = 40;
    b.min_area_px = 10.0;
    return b;
  }();
  double ball_radius_m = 0.035;
  /// Correct each measured centroid for the sphere's perspective image
  /// (stereo/cameras/sphere_image.h: the silhouette's centroid lies outward of the
  /// centre's projection, by up to 0.1 px), at the track's prediction, so
  /// that the triangulation and the updates see the centre's pixel. A
  /// centre placed from a cut blob's far edge (edge_cut) needs none.
  bool sphere_centroid = true;
  /// Exposure time: a moving ball smears over |image velocity| * exposure
  /// pixels, which the window size and the ballness test allow for. Image
  /// times are mid-exposure, where the centroid of the smear is.
  double exposure_s = 0.0;
  /// Chi-squared gate for one centroid (2 dof): 99.9 %.
  double gate_chi2 = 13.8;
  /// Balls expected in the scene; 0: unknown. While fewer are tracked, every
  /// field gets a full-frame search.
  int expected_balls = 0;
  /// With expected_balls = 0, a full-frame search for new balls every this
  /// many fields.
  int search_interval_fields = 30;
  /// A tentative track becomes an output after this many fields measured by
  /// two cameras or more (the search's pairing counts as the first).
  int confirm_fields = 3;
  /// A track predicted in view of some camera but measured in none for this
  /// many fields in a row is lost (coasting).
  int max_missed_fields = 8;
  /// ...or when its position is this uncertain (1-sigma, largest axis).
  double max_position_sigma_m = 0.6;
  /// Coasting tracks are re-identified by the search within this time.
  double coast_s = 2.0;
  /// Stereo pairing: largest RMS reprojection error of a triangulated pair.
  double max_pair_reprojection_px = 2.5;
  /// Image radius of a paired blob against the one its depth predicts.
  double min_radius_ratio = 0.6, max_radius_ratio = 1.6;
  /// Balls live in this box (world, metres); pairs outside it are ghosts.
  Eigen::AlignedBox3d volume{Eigen::Vector3d(-3, -3, -0.5), Eigen::Vector3d(3, 3, 5)};
  /// Re-identification gate of a coasting track (3 dof Mahalanobis^2).
  double reacquire_chi2 = 16.3;
  /// Impact detection from the innovations is on unless impacts come from a
  /// file that is known to be complete.
  bool detect_impacts = true;
  /// Manoeuvre retry: when a confirmed ball's centroid fails the gate in one
  /// camera while another camera's passes, the ball is there but the
  /// prediction is off (after an impact the velocity rests on the first
  /// field or two, which a glint next to the ball can bias). The field is
  /// updated again from the last state with the velocity widened by this
  /// much at most (BallisticFilter::widen_velocity: the smallest of 0.03,
  /// 0.1, 0.3 and 1 times it that makes more cameras agree), and the retry
  /// is kept when more cameras agree with it. Without it, the one camera
  /// left keeps the ball's image right while its depth drifts (up to 0.2 m
  /// with a low process noise). 0: off.
  ///
  /// The retry cannot tell, in its own field, a manoeuvre the model missed
  /// from an outlier in one camera (a glint, the other ball beside it in a
  /// crossing): both make the cameras disagree. The one-camera update is
  /// kept as the track's rival for one field; a missed manoeuvre persists
  /// (the old velocity's prediction drifts further from the ball), an
  /// outlier is gone, and the next field's centroids decide (more cameras
  /// agreeing, then the likelihood, whose Occam factor favours the narrower
  /// velocity). Taken for good at once, such outliers were 4-6 mm in depth
  /// and, with the velocity widened, took what the flight had taught with
  /// them.
  double manoeuvre_velocity_sigma_m_s = 0.5;
  /// A reported impact applies to the track within this distance of the
  /// striking body (or, without its position, to the lowest falling ball).
  double impact_radius_m = 0.3;
  /// Learn the impact law (restitution, its uncertainty and the residual)
  /// from the flights after reported impacts (ImpactLawEstimator); the
  /// configured law (flight.restitution, ...) is the prior until enough
  /// impacts are seen.
  bool learn_impact_law = true;
  ImpactLawEstimatorOptions impact_learning;

  /// Second look: a window that cut its ball (the blob touches the window's
  /// edge, neither the image's nor another window's) is placed again, once,
  /// centred on the cut blob and sized for a ball-radius error, and measured
  /// again in the same image. A hand stops a falling ball within one field
  /// (6 m/s to rest: the recording's catches), which moves it by a ball
  /// diameter from a ballistic prediction: the first window cuts it.
  bool second_look = true;
  /// Wide look: windows are placed for the models that gate
  /// (BallisticFilter::window_state: a flying ball's windows are not sized
  /// for the hand model it is 2 % likely to be in). A window that then
  /// fails (nothing, or not a ball, in it) is placed again for the whole
  /// mixture, hand included, and measured again in the same image: a catch
  /// moves the ball out of the flight's window within one field. On the
  /// renders: two 0.511 -> 0.496 of raw, five 1.002 -> 0.850. What it finds
  /// is gated as any centroid (by the models that gate): gating it by the
  /// hand model too took a glint beside a flying ball
  /// (StereoTracker.AnOutlierInOneCameraDoesNotUndoTheFlightsVelocity fails:
  /// velocity 1.38 m/s off), though five went to 0.766.
  bool wide_look = true;
  /// A ball cut by the image border (entering the view) is measured from
  /// its visible part and its predicted radius (edge_cut_ball), with the
  /// noise that inference has, instead of waiting a field until it is whole.
  /// The blob is first looked at again at full resolution around its visible
  /// part; it must pass the segment tests and then the gate like any centroid.
  bool edge_cut = true;
  /// ...also a ball leaving the view: its last fields cut by the border
  /// measure it too. A track started just below the border (high's first
  /// flight: four stereo fields before it leaves) gets its velocity for
  /// the flight above the view from a few more fields; on `high` the 1 kHz
  /// output out of view 1.95 -> 1.77 mm RMSE (worst 12.1 -> 10.9 mm), the
  /// other renders unchanged (no ball leaves their view).
  bool edge_cut_leaving = true;
  EdgeCutLimits edge_cut_limits;

  bool IsValid(std::string* error) const;
};

/// One ball as the world reports it.
struct StereoBallEstimate {
  int id = 0;
  double t_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Matrix3d position_covariance_m2 = Eigen::Matrix3d::Zero();
  /// RMS 1-sigma position uncertainty per axis: sqrt(trace(P_pp) / 3).
  double sigma_m() const;
  bool seen_last_field = false;  // measured in the latest field (else predicted)
};

/// What one camera's window did in one field (for statistics and figures).
struct WindowRecord {
  int track_id = 0;
  int camera = 0;
  Window window;
  WindowVerdict verdict = WindowVerdict::kEmpty;
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Identity();  // of the centroid
  bool out_of_frame = false;  // the window lies wholly outside the image
  long pixels_examined = 0;
  bool used = false;  // passed the gate and updated the track
  bool edge_cut = false;  // centre inferred from a ball cut by the image border
};

struct FieldReport {
  double t_capture_s = 0.0;
  long window_pixels = 0;   // pixels read by windows, all cameras
  long search_pixels = 0;   // pixels read by the full-frame search
  int windows = 0;
  int valid = 0, empty = 0, not_a_ball = 0, truncated = 0, out_of_frame = 0;
  int gated_out = 0;        // valid centroids that failed the gate
  int second_looks = 0;     // windows measured again around a cut blob
  int edge_cuts = 0;        // of which: balls cut by the image border, measured from the visible part
  int wide_looks = 0;       // failed windows placed again for the whole mixture (wide_look)
  int impacts_reported = 0, impacts_detected = 0;
  int manoeuvres = 0;       // fields updated again with the velocity widened (manoeuvre retry)
  int manoeuvres_undone = 0;  // retries the next field found to be an outlier (the rival won)
  int searched = 0;         // 1 when a full-frame search ran
  int acquired = 0, reacquired = 0, lost = 0, dropped = 0;
  int tracked = 0;          // output tracks after this field
  std::vector<WindowRecord> window_records;
  /// Each live track at this field: its prediction (what placed the
  /// windows), its estimate after the update, and the raw triangulation of
  /// its used centroids when two or more cameras measured it: the reference
  /// against which the observer's accuracy is judged.
  struct TrackPoint {
    int track_id = 0;
    bool confirmed = false;
    int cameras_used = 0;
    Eigen::Vector3d predicted_m = Eigen::Vector3d::Zero();
    Eigen::Vector3d filtered_m = Eigen::Vector3d::Zero();
    std::optional<Eigen::Vector3d> raw_m;
    /// The observer's probability that the ball is in a hand (0 without
    /// the held mode).
    double held_probability = 0.0;
  };
  std::vector<TrackPoint> track_points;
};

class StereoTracker {
 public:
  /// Throws std::invalid_argument when the options are invalid or the rig
  /// has fewer than two cameras.
  StereoTracker(CameraRig rig, const StereoTrackerOptions& options);

  /// One field: one image per rig camera (in rig order), all captured at
  /// t_capture_s (mid-exposure). Fields must come in capture order; an
  /// older field is counted and ignored.
  FieldReport process(double t_capture_s, std::span<const ImageView> images);

  /// Impacts must be reported before the first field captured after them.
  void report_impact(const ImpactReport& impact);

  /// Every output track predicted to t_s (latency compensation); pending
  /// impacts up to t_s are applied in the prediction.
  std::vector<StereoBallEstimate> state_at(double t_s) const;

  /// The law reported impacts are applied with now, and what taught it.
  ImpactLaw impact_law() const;
  const ImpactLawEstimator& impact_law_estimator() const { return impact_law_; }
  const CameraRig& rig() const { return rig_; }
  const StereoTrackerOptions& options() const { return o_; }
  long fields() const { return fields_; }
  long fields_out_of_order() const { return out_of_order_; }

 private:
  enum class Status { kTentative, kTracked, kCoasting };
  struct Track {
    int id = 0;
    Status status = Status::kTentative;
    BallisticFilter filter;
    int valid_fields = 0;
    int missed_fields = 0;            // in view but not measured, in a row
    std::vector<int> camera_failures; // per camera, in a row
    double last_seen_t_s = 0.0;
    bool seen_last_field = false;
    bool out_of_view = false;         // last field: predicted beyond or cut by every image's border
    /// The manoeuvre retry's alternative: the whole track as the update
    /// without the manoeuvre left it (one camera's centroid taken for an
    /// outlier: its filter, counters and law check), decided next field.
    std::shared_ptr<const Track> rival;
    /// The last update_track's centroids: how many were used and the sum of
    /// their log-likelihoods (constants dropped), to weigh a rival.
    int field_used = 0;
    double field_log_likelihood = 0.0;
    /// The latest reported impact applied to this track, for the exposure
    /// model of a field whose exposure contains it.
    struct AppliedImpact {
      double t_s = 0.0;
      Eigen::Vector3d v_before_m_s = Eigen::Vector3d::Zero(), v_after_m_s = Eigen::Vector3d::Zero();
    };
    std::optional<AppliedImpact> last_impact;
    /// What the flight after a reported impact says of the impact law: the
    /// flight measured on its own (the velocity unknown at the impact) and
    /// the law's prediction of it with no measurement; compared at the next
    /// reported impact (ImpactLawEstimator).
    struct LawCheck {
      BallisticFilter measured;
      BallisticFilter predicted;
      Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
      double approach_speed_m_s = 0.0;
      double restitution_used = 0.0;
      /// The velocity's variance the impact mapped over from before it, trace / 3.
      double prior_velocity_variance = 0.0;
      int stereo_fields = 0;
      int centroids_this_field = 0;
    };
    std::optional<LawCheck> law_check;
  };

  void apply_impacts_until(double t_s, FieldReport& report);
  /// Applies a reported impact to a track (at its time), closing the track's
  /// law check with a sample and opening the next.
  void apply_reported_impact(Track& track, const ImpactReport& impact);
  /// What the track's centroids at t_mid_s measure: the exposure average of
  /// a path bent by a reported impact inside the exposure (ExposureModel).
  ExposureModel exposure_model(Track& track, double t_mid_s);
  Track* track_for_impact(const ImpactReport& impact, std::vector<Track>& tracks) const;
  void measure_windows(double t_mid_s, std::span<const ImageView> images, FieldReport& report);
  /// The window request for `track` in camera c from the prediction `s`;
  /// none when the ball is behind the camera.
  std::optional<WindowRequest> window_request(const Track& track, int c, const BallisticState& s) const;
  /// Window i placed again for `request` (the others as they were) and
  /// measured in the same image; its pixels are counted.
  struct Look {
    Window window;
    WindowMeasurement measurement;
  };
  Look look_again(const ImageView& image, std::span<const WindowRequest> requests, std::size_t i,
                  const WindowRequest& request, FieldReport& report) const;
  /// The look replaces window i's first measurement.
  static void keep_look(std::size_t i, Look look, std::vector<Window>& windows,
                        std::vector<WindowMeasurement>& measurements, FieldReport& report);
  void wide_look(const ImageView& image, std::span<const WindowRequest> requests,
                 std::span<const std::optional<WindowRequest>> wide, std::vector<Window>& windows,
                 std::vector<WindowMeasurement>& measurements, FieldReport& report) const;
  void second_look(const ImageView& image, std::span<const WindowRequest> requests, std::vector<Window>& windows,
                   std::vector<WindowMeasurement>& measurements, FieldReport& report) const;
  void update_track(Track& track, double t_mid_s, std::span<WindowRecord* const> records,
                    FieldReport& report);
  /// One update's outcome (the track, the windows it used, its point and
  /// gate count in the report), so that a retry from another prediction can
  /// go back to it.
  struct UpdateOutcome {
    Track track;
    int gated_out = 0;
    std::vector<bool> used;
    FieldReport::TrackPoint point;
  };
  static UpdateOutcome outcome_of(const Track& track, std::span<WindowRecord* const> records,
                                  const FieldReport& report);
  static void restore(Track& track, const UpdateOutcome& outcome, std::span<WindowRecord* const> records,
                      FieldReport& report);
  /// The manoeuvre retry (StereoTrackerOptions::manoeuvre_velocity_sigma_m_s):
  /// `pre_update` is the track before update_track, `last` its filter
  /// before this field's prediction.
  /// The field's prediction of a filter: in flight (no mode switching) when
  /// the ball was out of every camera's view.
  static void predict_for_field(BallisticFilter& filter, bool out_of_view, double t_s);
  static long count_used(std::span<WindowRecord* const> records);
  /// Another attempt at this field: `base` with `filter` (already at the
  /// field's time), the gated-out count as before the first, updated.
  void update_again(Track& track, const Track& base, BallisticFilter filter, int gated_before, double t_mid_s,
                    std::span<WindowRecord* const> records, FieldReport& report);
  /// After update_track: the rival (if any) updated from the same
  /// centroids; the better of the two becomes the track.
  void decide_rival(Track& track, Track& saved, BallisticFilter& last, int gated_before, double t_mid_s,
                    std::span<WindowRecord* const> records, FieldReport& report);
  void retry_manoeuvre(Track& track, const Track& pre_update, const BallisticFilter& last, int gated_before,
                       double t_mid_s, std::span<WindowRecord* const> records, FieldReport& report);
  void search(double t_mid_s, std::span<const ImageView> images, FieldReport& report);
  void prune(double t_mid_s, FieldReport& report);
  double expected_radius_px(const PinholeCamera& camera, const Eigen::Vector3d& p) const;

  CameraRig rig_;
  StereoTrackerOptions o_;
  WindowManager windows_;
  std::vector<Track> tracks_;
  std::vector<ImpactReport> pending_impacts_;  // sorted by time
  ImpactLawEstimator impact_law_;
  int next_id_ = 1;
  long fields_ = 0;
  long out_of_order_ = 0;
  double last_t_s_ = -1e300;
  long fields_since_search_ = 1 << 20;
  BlobSearchScratch search_scratch_;
};

}  // namespace vigil
