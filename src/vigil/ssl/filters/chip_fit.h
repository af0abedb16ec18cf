// Is this ball flying? Batch fits of a ball's recent sightings to tell a
// chip kick from a ball on the floor, and to start the chip filter.
//
// SSL-Vision reports a flying ball at its ground projection through each
// camera (ssl/filters/ground_projection.h), so a chip looks, to a tracker that
// believes the ball rolls, like a ball that speeds up away from the camera
// and then slows down again, and two cameras in their overlap see it at two
// different places. Both effects follow from one 3D parabola:
//   p(t) = p0 + v0 (t - t0) + g (t - t0)^2 / 2,   g = (0, 0, -9.81) m/s^2,
// seen by camera c at ground_projection(p(t), C_c).
//
// fit_ballistic: the six unknowns (p0, v0) from n sightings. Multiplying the
//   projection by the depth (C_z - p_z) makes every sighting two equations
//   that are linear in the unknowns, so a weighted linear least-squares
//   solve gives the start without any guess; Gauss-Newton iterations on the
//   true (pixel-free, field-plane) residual then make it the maximum-
//   likelihood fit with its covariance.
// fit_flat: the same sightings explained by a ball on the floor with a
//   constant acceleration in the plane (also six unknowns). It is more
//   flexible than the real rolling model, so a chip is only declared when
//   the parabola explains the sightings much better than anything on the
//   floor can.
// detect_chip: the decision, with the thresholds in ChipDetectOptions.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/filters/flight_deceleration.h"
#include "vigil/core/kalman.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

namespace vigil {

/// One camera's report of a ball: the ground projection and the centre of
/// the camera that made it.
struct GroundSighting {
  TimeS t_s = 0.0;
  Eigen::Vector2d g_F_m = Eigen::Vector2d::Zero();
  Eigen::Vector3d p_FC_m = Eigen::Vector3d::Zero();
  bool operator==(const GroundSighting&) const = default;
};

/// The earliest and latest time of some sightings (not necessarily in
/// time order: several cameras' are interleaved). Not empty.
struct SightingSpan {
  TimeS first_s = 0.0, last_s = 0.0;
  double length_s() const { return last_s - first_s; }
};
SightingSpan sighting_span(std::span<const GroundSighting> sightings);

/// Where and when the ball was last seen on the floor before the kick: the
/// parabola passes there (at the floor contact height) shortly after. Much
/// stronger than a height prior alone: with it one camera pins a chip down.
struct LaunchPoint {
  TimeS t_s = 0.0;
  Eigen::Vector2d p_F_m = Eigen::Vector2d::Zero();
  double sigma_xy_m = 0.05;  // the kick comes up to a frame after: ~6 m/s x 1/60 s / 2
  double sigma_z_m = 0.03;
  bool operator==(const LaunchPoint&) const = default;
};

struct ChipFitOptions {
  double gravity_m_s2 = 9.81;
  double plane_z_m = 0.0215;           // the ball radius: vision's projection plane
  double measurement_sigma_m = 0.003;  // per axis, of one sighting
  int gauss_newton_iterations = 3;
  /// A chip starts on the floor: a prior on the height at t0, 1-sigma (the
  /// first sighting comes up to a frame after the kick, when the ball has
  /// risen by up to ~0.1 m). One camera alone cannot tell a ball's height
  /// from its distance along the ray; this keeps its fit on the ball. 0: none.
  double z0_prior_sigma_m = 0.1;
  /// When known, replaces the z0 prior.
  std::optional<LaunchPoint> launch;
  /// A prior on the launch elevation, atan2(vz0, |v0_xy|), 1-sigma in
  /// degrees; 0: none. One camera that a chip flies towards or away from
  /// sees only a combination of the speed along its ray and the upward
  /// speed for the first ~10 frames (both move the ground projection the
  /// same way; only gravity's second-order terms tell them apart). Chip
  /// kickers launch near a fixed angle (their mechanics: most near 45
  /// degrees), so the angle splits the combination from the first frames;
  /// the sightings take over as they accumulate.
  double elevation_prior_deg = 0.0;
  double elevation_sigma_deg = 0.0;
  /// The ball brakes horizontally in the air at this constant rate along
  /// its launch direction (chip_filter.h, ChipFilterOptions); fit_ballistic
  /// fits the parabola with it (its linear start without).
  double horizontal_decel_m_s2 = 0.0;
  bool operator==(const ChipFitOptions&) const = default;
};

struct BallisticFit {
  bool ok = false;
  TimeS t0_s = 0.0;
  Eigen::Vector3d p0_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v0_m_s = Eigen::Vector3d::Zero();
  kalman::Mat<6> covariance = kalman::Mat<6>::Zero();  // of [p0, v0]
  double chi2 = 0.0;  // sum of squared residuals / sigma^2
  int n = 0;
  double horizontal_decel_m_s2 = 0.0;  // the braking it was fitted with

  /// Position and velocity at t on the fitted parabola (no bounce).
  Eigen::Vector3d position_at(TimeS t, double gravity_m_s2) const;
  Eigen::Vector3d velocity_at(TimeS t, double gravity_m_s2) const;
};

struct FlatFit {
  bool ok = false;
  TimeS t0_s = 0.0;
  Eigen::Vector2d p0_m = Eigen::Vector2d::Zero();
  Eigen::Vector2d v0_m_s = Eigen::Vector2d::Zero();
  Eigen::Vector2d a_m_s2 = Eigen::Vector2d::Zero();
  double chi2 = 0.0;
  int n = 0;
};

BallisticFit fit_ballistic(std::span<const GroundSighting> sightings, TimeS t0_s, const ChipFitOptions& o);
/// fit_ballistic's Gauss-Newton from a given start instead of the linear
/// solve: with few sightings of one camera the likelihood has a long valley
/// along the ray, and the linear start can lie metres out in it, where the
/// priors' pull is too nonlinear for a few iterations. Callers that need the
/// best fit (the chip floor, ssl/eval/chip_floor.h) start from several points.
BallisticFit fit_ballistic_from_start(std::span<const GroundSighting> sightings, TimeS t0_s, const ChipFitOptions& o,
                                      const Eigen::Vector3d& p0_m, const Eigen::Vector3d& v0_m_s);

/// One hop's ground projections (a flight between two floor contacts, seen
/// by cameras that report no heights) fitted by a parabola that also brakes
/// horizontally: p_xy(t) = p0 + v0 tau - a u tau^2 / 2, u = v0_xy / |v0_xy|
/// (grSim brakes a ball in the air at a constant 0.45 m/s^2, whatever its
/// speed; real air drag is a tenth of that). Gauss-Newton in the seven
/// unknowns from fit_ballistic's six (no launch or elevation prior: a hop
/// after a bounce has neither). The result is what a measured hop's HopFit
/// gives (flight_deceleration.h): a (positive when slowing), its variance
/// from the fit (scaled up by chi2 per degree of freedom when worse than
/// the noise), no cross term. Not ok when the hop is too short or slow to
/// say anything, or one camera's view leaves the fit degenerate.
HopFit::Result fit_projected_hop(std::span<const GroundSighting> sightings, const ChipFitOptions& o,
                                 int min_sightings = 10, double min_span_s = 0.2, double min_speed_m_s = 0.5);
FlatFit fit_flat(std::span<const GroundSighting> sightings, TimeS t0_s, const ChipFitOptions& o);

/// The slide deceleration that best explains the sightings of a ball kicked
/// at t0 (still sliding then; model's acc_roll and k_switch held): a
/// golden-section search of the two-phase fit's chi2 over [lo, hi] m/s^2
/// (negative), and that fit; and how well the sightings determine the
/// value: its 1-sigma from the chi2's curvature about the minimum,
/// sigma^2 = 2 / (d^2 chi2 / da^2), taken over +-1 m/s^2 (and scaled up by
/// chi2 per degree of freedom when the fit is worse than the noise says).
/// A kick seen for too short a slide leaves the chi2 flat: a wide sigma
/// (infinite when flat).
struct SlideFit {
  double acc_slide_m_s2 = 0.0;
  double sigma_m_s2 = std::numeric_limits<double>::infinity();
  FlatFit fit;  // p0, v0 and chi2 at acc_slide_m_s2
};
SlideFit fit_slide_acceleration(std::span<const GroundSighting> sightings, TimeS t0_s,
                                const BallModelStraightTwoPhase& model, const ChipFitOptions& o,
                                double lo_m_s2 = -30.0, double hi_m_s2 = -0.5);

/// fit_slide_acceleration for a kick from p_kick, where the ball was last
/// seen at t_before, before the sightings (the first at t_first): the
/// slide starts at the kick, at an unknown instant in between, not at the
/// first sighting. Started there, the fit would have the ball reach its
/// rolling speed k_switch |v0| from a speed already braked for part of a
/// frame: it would need a harder slide to end on time (grSim kicks just
/// after a frame: -14 to -20 m/s^2 for its -10). The kick instant is where
/// the fitted track, run back, passes p_kick (within [t_before, t_first]),
/// refined with the fit from there; the fit returned is at that instant
/// (fit.t0_s; p0 and v0 there).
SlideFit fit_slide_from_kick(std::span<const GroundSighting> sightings, const Eigen::Vector2d& p_kick_m,
                             TimeS t_before_s, TimeS t_first_s, const BallModelStraightTwoPhase& model,
                             const ChipFitOptions& o, double lo_m_s2 = -30.0, double hi_m_s2 = -0.5);

/// The same sightings explained by the tracker's own rolling model: kicked
/// at t0 with velocity v0 from p0, then sliding and rolling as `model` says
/// (Gauss-Newton from the constant-acceleration fit; a_m_s2 is left zero).
/// Stricter than fit_flat: a rolling ball cannot keep its speed, which a
/// chip's ground projection seen by one camera nearly does.
FlatFit fit_rolling(std::span<const GroundSighting> sightings, TimeS t0_s, const BallModelStraightTwoPhase& model,
                    const ChipFitOptions& o);

/// The floor hypothesis of a ball kicked from a known launch point just
/// before t0: it slides from t0 (a kicked ball leaves the kicker without
/// spin) until it rolls, as `model` says, but with its slide deceleration a
/// parameter under a Gaussian prior (mean model.acc_slide_m_s2, 1-sigma
/// slide_sigma_m_s2: published values can be far off), fitted by a golden-
/// section search over +-3 sigma (kept below -0.5 m/s^2). chi2 includes the
/// prior's term, so that it is a -2 log-likelihood comparable with the
/// ballistic fit's (which includes its launch prior). Much stiffer than
/// fit_rolling, which may take the ball as rolling already at t0: a chip
/// seen by a camera it flies away from projects at nearly constant speed,
/// which a rolling ball nearly does and a ball just kicked does not.
struct KickedSlideFit {
  double acc_slide_m_s2 = 0.0;
  FlatFit fit;  // chi2 with the prior's term
};
/// search_iterations: the golden-section steps (each one rolling fit; 14
/// narrow 18 m/s^2 to about 0.05); 0: the prior's mean only, one fit.
KickedSlideFit fit_kicked_slide(std::span<const GroundSighting> sightings, TimeS t0_s,
                                const BallModelStraightTwoPhase& model, const ChipFitOptions& o,
                                double slide_sigma_m_s2, int search_iterations = 14);

struct ChipDetectOptions {
  int min_sightings = 8;
  /// With a launch point (a kick watch: where and when the ball was last
  /// seen on the floor) the parabola has three fewer free parameters and
  /// the floor hypothesis is a ball kicked from there (fit_kicked_slide):
  /// this few sightings suffice.
  int min_sightings_launched = 5;
  /// With a launch point, the floor hypothesis is a ball kicked from there
  /// (fit_kicked_slide); false: fit_rolling, as without one.
  bool kicked_floor = true;
  /// The kicked floor hypothesis' prior on the slide deceleration, 1-sigma
  /// (m/s^2): it is a parameter of that fit, not the model's value. The
  /// value in use is published, or learned from a few kicks, and can be off
  /// by several m/s^2; a floor hypothesis held to it fails on a kick that
  /// slides otherwise, and the parabola then wins by default. 0: no kicked
  /// floor hypothesis (fit_rolling).
  double slide_sigma_m_s2 = 3.0;
  /// The kicked floor hypothesis' search for its slide deceleration
  /// (fit_kicked_slide's search_iterations).
  int slide_search_iterations = 14;
  /// The kicked floor hypothesis only when the first sighting comes this
  /// soon after the launch (later: the ball may be rolling already).
  double max_launch_gap_s = 0.035;
  /// With the kicked floor hypothesis, vz0 this many standard deviations
  /// above zero (min_vz_sigmas otherwise). One camera pins the launch
  /// speed's split between height and the speed along its ray down only
  /// from second-order terms: after 7 frames it is still +-2 m/s, while the
  /// floor hypothesis already fails by far (chi2 gain 30). The likelihood
  /// ratio decides; the chip filter then refines the height.
  double min_vz_sigmas_launched = 0.0;
  double min_span_s = 0.05;        // three frames at 60 Hz
  /// A chip kick leaves the floor at 1 m/s or more; slower hops stay below
  /// a few centimetres, within what the rolling filter tolerates.
  double min_vz_m_s = 1.0;
  double min_vz_sigmas = 4.0;      // vz0 this many standard deviations above zero
  /// chi2(flat) - chi2(ballistic): the parabola must explain the sightings
  /// this much better (both fits have six unknowns). 15 (was 25): chips_proj
  /// 25.78 -> 23.16 mm, the simulated chips over seeds 3 5 7 9 11 13 4 %
  /// less squared error, no false chip in the tests' floor balls or the
  /// match; 10 lets a burst of false balls fly and take over
  /// (Tracker.FalseBallBurstsNeverTakeOverWhileTheBallIsSeen).
  double min_chi2_gain = 15.0;
  /// ... and be consistent with the measurement noise itself.
  double max_chi2_per_dof = 4.0;
  /// No chip kick in the league goes higher (the fit of an ambiguous ray
  /// can).
  double max_apex_m = 2.5;
  bool operator==(const ChipDetectOptions&) const = default;
};

struct ChipDecision {
  bool chip = false;
  BallisticFit ballistic;
  FlatFit flat;  // fitted only when the parabola passed its own tests
};

/// Fits both models (t0 = the first sighting's time) and decides. With a
/// rolling model, the floor hypothesis is that model (fit_rolling, or
/// fit_kicked_slide with a launch point just before t0); without, the more
/// permissive constant acceleration (fit_flat).
ChipDecision detect_chip(std::span<const GroundSighting> sightings, const ChipFitOptions& fit,
                         const ChipDetectOptions& o, const BallModelStraightTwoPhase* rolling = nullptr);

/// detect_chip with a memory of its last few calls. A kick watch asks
/// again at every step, also at the steps that brought it no new sighting
/// (with unsynchronised cameras most steps are another camera's frame), and
/// detect_chip is a pure function of its arguments: a call whose arguments
/// equal a remembered call's gets that call's decision, exactly.
class DetectChipMemo {
 public:
  ChipDecision operator()(std::span<const GroundSighting> sightings, const ChipFitOptions& fit,
                          const ChipDetectOptions& o, const BallModelStraightTwoPhase* rolling);
  std::uint64_t calls() const { return calls_; }
  std::uint64_t hits() const { return hits_; }

 private:
  struct Entry {
    std::vector<GroundSighting> sightings;
    ChipFitOptions fit;
    ChipDetectOptions o;
    std::optional<BallModelStraightTwoPhase> rolling;
    ChipDecision decision;
    bool used = false;
  };
  static constexpr std::size_t kEntries = 4;
  std::array<Entry, kEntries> entries_{};
  std::size_t next_ = 0;
  std::uint64_t calls_ = 0, hits_ = 0;
};

}  // namespace vigil
