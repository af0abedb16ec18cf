// Kalman filter for one ball in free flight: the juggling sensor's observer.
//
// State x = [p (3), v (3)], world frame (z up), SI. Process model: Newton's
// law under gravity, plus an optional quadratic air drag a = -k |v| v.
//   Without drag the flight is integrated exactly:
//     p <- p + v dt + g dt^2 / 2,  v <- v + g dt,  F = [I dt*I; 0 I]
//   (the paper's A_s and u_s). With drag, RK4 in steps of at most 2 ms and
//   the linearised F of each step.
// Process noise: white acceleration of spectral density q for everything
// Newton's law misses (spin, drag error, wrong g): the paper's n_N.
//
// Measurements come in two kinds:
//   - one camera's ball centroid (2 pixels), through the camera's projection
//     and its Jacobian (an extended Kalman update). A ball seen by only one
//     camera (the other occluded or out of frame) still corrects the filter,
//     which the paper's stereo-only observer could not do;
//   - a triangulated 3D position (the paper's p+), for initialisation.
// The paper's dead-beat observer is the special case of an infinite process
// noise; a Kalman gain is the principled choice it names (footnote 2).
//
// Impacts: an impact makes the velocity jump. When the striking body's state
// is known, the jump comes from a restitution model; otherwise the velocity is
// uncertain again. Impacts that nobody reported are found from the
// innovations (a measurement that fails the gate of a flying ball).
//
// Held mode (optional, HeldModelOptions): a juggled ball spends much of its
// time out of free flight: caught, carried, thrown, resting after a landing.
// There Newton's law under gravity alone is wrong by up to g at rest and by
// 50-200 m/s^2 while a hand catches or throws. With the held mode on, the
// filter is an interacting multiple model (IMM) estimator of two models on
// the same state:
//   0 ballistic  the free flight above;
//   1 held       no gravity; the velocity relaxes to zero with time constant
//                tau (a hand brings a ball to rest) under white acceleration
//                noise of the hand's size: per axis
//                  v <- a v,  p <- p + tau (1 - a) v,  a = exp(-dt / tau).
// The mode is a continuous-time Markov chain (mean dwell times in flight and
// in the hand). Every predict() mixes the models with the transition
// probabilities over dt and propagates each; every update weighs the models
// by the likelihood of the innovation, N(y; 0, S), and updates both. state()
// is the moment-matched mixture, which the windows and outputs use. A centroid
// is valid when either model's gate holds (the union of validation regions).
//
// Quiet flight (optional, QuietFlightOptions): a third model, free flight
// with a far lower unmodelled acceleration. A ball that obeys Newton's law
// (no spin to speak of, drag modelled) is averaged down over its whole
// flight, and through reported impacts, by this model; a ball that does not
// (spin, a drag the model misses, a touch) is carried by the ordinary flight
// model, whose noise leaves room for it. The likelihoods choose between them
// field by field, the textbook use of an IMM (non-manoeuvring against
// manoeuvring). Hands throw into the ordinary flight model.
#pragma once

#include "vigil/stereo/cameras/pinhole_camera.h"
#include "vigil/stereo/filters/impact_law.h"
#include "vigil/core/kalman.h"
#include "vigil/stereo/measurements/impact.h"

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

namespace vigil {

/// The second model of the IMM (see the header comment). Defaults are set for
/// hand juggling, from the recording in ../shared/data/real/juggling/: at
/// rest in a hand the ballistic model is wrong by g; catches and throws
/// accelerate the ball by 50-200 m/s^2 for 0.05-0.1 s.
struct HeldModelOptions {
  bool enabled = false;
  /// White acceleration noise of the hand, 1-sigma over one second (m/s^2).
  /// Large enough that a catch (6 m/s lost in about 0.1 s) stays inside the
  /// gate, small enough that a ball at rest keeps a small window.
  double accel_sigma_m_s2 = 25.0;
  /// A held ball's velocity relaxes to zero with this time constant (s): a
  /// hand has a reach, so a held ball's position uncertainty grows like a
  /// random walk (bounded velocity), not without bound like a
  /// constant-velocity model's. <= 0: constant velocity (no relaxation).
  double velocity_time_constant_s = 0.3;
  /// Constant acceleration instead (> 0): the held model's state also
  /// holds the hand's acceleration, driven by white jerk of this size
  /// (1-sigma over one second, m/s^3), and accel_sigma_m_s2 and
  /// velocity_time_constant_s are not used. A hand carries a ball along a
  /// smooth path and throws it with a sustained push (the renders' hands:
  /// 30 m/s^2 for 0.14 s): a model that knows the push predicts the next
  /// field to millimetres where the random-acceleration model's prediction
  /// spreads 30 mm, so that the likelihoods tell a held ball from a flying
  /// one. 0: the random-acceleration model.
  double jerk_sigma_m_s3 = 0.0;
  /// The hand's acceleration when nothing is known of it (a fresh track),
  /// 1-sigma per axis (m/s^2); with jerk_sigma_m_s3 > 0 only.
  double initial_accel_sigma_m_s2 = 20.0;
  /// Mean time a ball stays in flight before a hand takes it, and in a hand
  /// before it flies (s): the Markov chain's rates are their inverses.
  /// Flights of juggling balls last 0.3-1.3 s, holds 0.1-4 s.
  double mean_flight_s = 0.8;
  double mean_held_s = 0.5;
  /// Probability of the held mode for a fresh track (init()): a ball found
  /// by the search is as likely in a hand as in the air.
  double initial_held_probability = 0.5;
  /// Floor on either mode's probability, so that a mode is never ruled out
  /// for good by one outlying measurement.
  double min_probability = 1e-4;
  /// The held model takes part in the gate (the union of the models'
  /// validation regions) only when at least this probable; the flight
  /// models always do (BallisticFilter::gates). The held model's gate is
  /// wide: while a ball flies, it would accept another ball crossing the
  /// window. A catch then fails the ballistic gate, is taken for an impact
  /// (StereoTracker: two cameras must agree), and the likelihoods move the
  /// mode to held in the fields after.
  double gate_min_probability = 0.05;
  bool IsValid(std::string* error) const;
};

/// The quiet flight model of the IMM (see the header comment).
struct QuietFlightOptions {
  bool enabled = false;
  /// Unmodelled acceleration of a ball that obeys the model, 1-sigma over
  /// one second (m/s^2): 0.003 keeps a flight's velocity to 3 mm/s over a
  /// second, so that the flight's measurements and a well-known impact law
  /// carry across the flight. The model must then be complete: a drag the
  /// observer is not told of (BallisticFilterOptions::drag_per_m) is 0.27
  /// m/s^2 on a 35 mm ball at 5 m/s, too little for the likelihoods to
  /// leave this model in a field, enough to bias it over a flight. (0.003
  /// against 0.01, estimate / raw: two 0.495 -> 0.461, cross 0.517 ->
  /// 0.489, high 0.519 -> 0.494, five 0.760 -> 0.749, the real recording
  /// 0.957 unchanged; two rendered with drag 0.011 / m, the observer told
  /// of it 0.491 -> 0.452, not told 0.552 -> 0.583. 0.001 gains another
  /// 0.005-0.008 on the renders and loses as much more without the drag.)
  double accel_sigma_m_s2 = 0.003;
  /// Mean time a ball stays quiet before it is disturbed, and disturbed
  /// before it is quiet again (s). A flight lasts 0.3-1.3 s. The way back
  /// to quiet is slow on purpose: every field the chain moves
  /// dt / mean_disturbed_s of the disturbed mass into the quiet model, and
  /// the mixing brings the ordinary model's looser covariance with it. At
  /// 0.2 s that leak undid much of the quiet model's memory (estimate / raw
  /// on the renders two, cross, high 0.562 / 0.531 / 0.528, the real
  /// recording 1.046); at 1 s the likelihoods move the mass instead (0.533
  /// / 0.535 / 0.523, recording 0.995; 2 s gives the same).
  double mean_quiet_s = 1.0;
  double mean_disturbed_s = 1.0;
  bool IsValid(std::string* error) const;
};

struct BallisticFilterOptions {
  Eigen::Vector3d gravity_m_s2{0.0, 0.0, -9.81};
  /// Quadratic drag coefficient k (1/m) in a = -k |v| v: rho C_d A / (2 m).
  /// 0 for heavy juggling balls over short flights; a table-tennis ball has
  /// about 0.1-0.2.
  double drag_per_m = 0.0;
  /// Unmodelled acceleration, 1-sigma over one second (q = sigma^2). Low,
  /// so that a flight averages its measurements down (at 0.5 the position
  /// diffused 0.6 mm a field at 60 Hz, as much as the raw triangulation's
  /// noise): impacts are events (reported: restitution map; unreported:
  /// the innovations), and a manoeuvre the model misses is caught by the
  /// tracker's retry with a widened velocity. 0.1 leaves room for a real
  /// ball's drag error and spin (a juggling ball's drag at 4 m/s is about
  /// 0.2 m/s^2, which --drag models).
  double accel_sigma_m_s2 = 0.1;
  /// Uncertainty of a fresh track's velocity (thrown balls reach ~8 m/s).
  double init_velocity_sigma_m_s = 4.0;
  /// Impact with the striking body's state: restitution along the body's
  /// motion. The new velocity is a linear function of the old one (and of
  /// the body's), so its covariance is carried through that map, cross-
  /// covariance with the position included: what the flight before the
  /// impact taught about the velocity is kept. On top of it, the
  /// restitution's own uncertainty (1-sigma, along the normal, times the
  /// approach speed) and an isotropic residual for the body's velocity
  /// error, friction and spin. Neither is measured on real hardware: the
  /// rendered scenarios' impacts follow the model exactly, so these are
  /// assumptions (a paddle's restitution varies by a few per cent with the
  /// contact point; an arm's velocity from its encoders is good to about
  /// 0.1 m/s). The manoeuvre retry (StereoTracker) catches impacts worse
  /// than that.
  double restitution = 0.8;
  double restitution_sigma = 0.03;
  double impact_velocity_sigma_m_s = 0.15;
  /// The three above as an ImpactLaw.
  ImpactLaw impact_law() const { return {restitution, restitution_sigma, impact_velocity_sigma_m_s}; }
  /// Impact without the body's state (times only, or found from the
  /// innovations): the velocity is this uncertain afterwards.
  double unknown_impact_velocity_sigma_m_s = 4.0;
  /// The held/carried mode (IMM); off by default: a bat-juggling robot's
  /// balls only fly.
  HeldModelOptions held;
  /// The quiet flight mode (IMM); off by default.
  QuietFlightOptions quiet;
};

/// What a centroid measures. An image is the average of the ball's path over
/// the exposure; in flight that is the mid-exposure position (the parabola's
/// average is off by g e^2 / 24, 7 um at 4 ms). An impact inside the
/// exposure bends the path into a V: the image then shows
///   p + velocity_gain_s * v + offset_m
/// with p, v the state at mid-exposure (see exposure_model_for_impact).
/// A thresholded centroid is not quite the time average, though: its mask is
/// the region the ball swept, whose centroid is the middle of the V's
/// extent (up to |dv| e / 16 from the time average, at an impact at
/// mid-exposure; 1.2 mm measured on `two`). sigma_m carries that, per axis,
/// added to the centroid's noise through the projection.
struct ExposureModel {
  double velocity_gain_s = 0.0;
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
  double sigma_m = 0.0;
  bool trivial() const { return velocity_gain_s == 0.0 && offset_m.isZero() && sigma_m == 0.0; }
};

/// The exposure model of a field of exposure `exposure_s` centred on
/// t_mid_s, with an impact at t_impact_s that changed the velocity from
/// v_before to v_after. The part of the exposure on the far side of the
/// impact, L, adds (v_far - v_near) L^2 / (2 e) to the average:
///   impact before mid-exposure (the state is after it): gain L^2 / (2e),
///     offset -v_before L^2 / (2e) (the state's own velocity enters);
///   impact after mid-exposure (the state is before it): offset
///     (v_after - v_before) L^2 / (2e), v_after from the restitution model.
/// An impact outside the exposure: the trivial model.
ExposureModel exposure_model_for_impact(double t_mid_s, double exposure_s, double t_impact_s,
                                        const Eigen::Vector3d& v_before_m_s, const Eigen::Vector3d& v_after_m_s);

struct BallisticState {
  double t_s = 0.0;
  kalman::Vec<6> x = kalman::Vec<6>::Zero();
  kalman::Mat<6> P = kalman::Mat<6>::Identity();
  Eigen::Vector3d position() const { return x.head<3>(); }
  Eigen::Vector3d velocity() const { return x.tail<3>(); }
  Eigen::Matrix3d position_covariance() const { return P.topLeftCorner<3, 3>(); }
};

class BallisticFilter {
 public:
  explicit BallisticFilter(const BallisticFilterOptions& options = {}) : o_(options) { setup_modes(); }

  void init(double t_s, const Eigen::Vector3d& p_m, const Eigen::Matrix3d& P_p,
            const Eigen::Vector3d& v_m_s, double velocity_sigma_m_s);

  /// Moves the state to t_s (>= time(); earlier times are ignored: the
  /// caller keeps measurements in capture order). With the held mode, the
  /// models are mixed with the mode transitions over the interval first.
  void predict(double t_s);
  /// Like predict(), but the ball is known to be in free flight meanwhile
  /// (out of every camera's view: hands are in view): no mode transitions,
  /// and the held model carries the ballistic prediction, so that a long
  /// unseen flight does not leave a diverged held hypothesis behind.
  void predict_in_flight(double t_s);
  /// The state at t_s without committing: the paper's forward extrapolation
  /// F^(L + j tau_r)(w_hat) for the robot's 1 kHz output.
  BallisticState peek(double t_s) const;

  /// Innovation of a centroid in one camera against the current state; no
  /// value when the ball is behind that camera. With the held mode: the
  /// innovation of the model that explains the centroid best (smallest
  /// NIS), so that gating on it is the union of the models' gates; the
  /// update recomputes each model's own innovation.
  /// `exposure`: what the centroid measures (ExposureModel; default the
  /// mid-exposure position); the update must be given the same.
  std::optional<kalman::Innovation<2>> pixel_innovation(const PinholeCamera& camera,
                                                        const Eigen::Vector2d& pixel,
                                                        const Eigen::Matrix2d& R_px2,
                                                        const ExposureModel& exposure = {}) const;
  void apply_pixel_update(const PinholeCamera& camera, const Eigen::Matrix2d& R_px2,
                          const kalman::Innovation<2>& in, const ExposureModel& exposure = {});
  /// The same with the centroid itself, which the held mode needs to form
  /// each model's innovation (the three-argument form recovers it from the
  /// model whose innovation `in` is).
  void apply_pixel_update(const PinholeCamera& camera, const Eigen::Vector2d& pixel,
                          const Eigen::Matrix2d& R_px2, const kalman::Innovation<2>& in,
                          const ExposureModel& exposure = {});

  kalman::Innovation<3> position_innovation(const Eigen::Vector3d& z_m,
                                            const Eigen::Matrix3d& R_m2) const;
  void apply_position_update(const Eigen::Matrix3d& R_m2, const kalman::Innovation<3>& in);
  void apply_position_update(const Eigen::Vector3d& z_m, const Eigen::Matrix3d& R_m2,
                             const kalman::Innovation<3>& in);

  /// An impact at the current time (predict() to the impact time first),
  /// with the options' law or a given one (ImpactLawEstimator's).
  void apply_impact(const std::optional<StrikingBody>& body);
  void apply_impact(const std::optional<StrikingBody>& body, const ImpactLaw& law);
  /// A manoeuvre at the current time: the velocity may have changed by
  /// about sigma_m_s (1-sigma per axis) in a way the process noise does not
  /// cover (a glancing or mis-modelled impact, a hand's touch). Unlike an
  /// impact it keeps the velocity and its correlations and only adds the
  /// uncertainty, so measurements that agree with the old velocity keep it.
  void widen_velocity(double sigma_m_s);

  /// The estimate: with more than one model, their mixture.
  const BallisticState& state() const { return s_; }
  /// The mixture of the models that take part in the gate (gates()): where
  /// a centroid will be accepted, which is what a window must cover first.
  /// It differs from state() only while the held model is too unlikely to
  /// gate; its wide prediction (30 mm a field) would otherwise size every
  /// flying ball's windows, and a large window holds more of what is not
  /// the ball (StereoTracker looks wider only when this window fails).
  BallisticState window_state() const;
  double time() const { return s_.t_s; }
  const BallisticFilterOptions& options() const { return o_; }
  /// The models' indices: flight is 0; held and quiet follow when enabled,
  /// in that order (-1 when off).
  int held_mode() const { return held_mode_; }
  int quiet_mode() const { return quiet_mode_; }
  int modes() const { return modes_; }
  /// Probability that the ball is held, or in quiet flight (0 when off).
  double held_probability() const { return held_mode_ >= 0 ? mu_[static_cast<std::size_t>(held_mode_)] : 0.0; }
  double mode_probability(int mode) const { return imm() ? mu_[static_cast<std::size_t>(mode)] : 1.0; }
  double quiet_probability() const { return quiet_mode_ >= 0 ? mu_[static_cast<std::size_t>(quiet_mode_)] : 0.0; }
  /// The held model's estimate of the hand's acceleration (zero unless
  /// HeldModelOptions::jerk_sigma_m_s3 > 0).
  Eigen::Vector3d held_acceleration() const { return held_accelerates() ? held_a_.a : Eigen::Vector3d::Zero(); }
  /// One model's state (= state() with a single model).
  const BallisticState& model_state(int mode) const { return imm() ? m_[static_cast<std::size_t>(mode)] : s_; }

 private:
  static constexpr int kMaxModes = 3;
  enum class Kind { kFlight, kHeld };
  bool imm() const { return modes_ > 1; }
  void setup_modes();
  static void propagate(const BallisticFilterOptions& o, double accel_sigma_m_s2, BallisticState& s, double dt);
  static void propagate_held(const HeldModelOptions& o, BallisticState& s, double dt);
  /// The held model's acceleration (HeldModelOptions::jerk_sigma_m_s3 > 0):
  /// its mean, its covariance and its cross-covariance with the model's
  /// [p, v]. Kept beside the model's BallisticState so that every model
  /// shares the [p, v] state the mixing and the tracker work on.
  struct HeldAcceleration {
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    Eigen::Matrix3d P_aa = Eigen::Matrix3d::Zero();
    kalman::Mat<3, 6> P_ax = kalman::Mat<3, 6>::Zero();
  };
  bool held_accelerates() const { return held_mode_ >= 0 && o_.held.jerk_sigma_m_s3 > 0.0; }
  void propagate_held_accelerating(double dt);
  /// The held model's acceleration after the mixing (weights w of the
  /// models into it, x_mixed its mixed [p, v]): the IMM mixing of the
  /// augmented state, a flight model's acceleration being gravity give or
  /// take the hand's prior.
  void mix_held_acceleration(const std::array<double, kMaxModes>& w, const kalman::Vec<6>& x_mixed);
  /// The acceleration's part of an update of the held model with
  /// measurement matrix H and innovation `in`; call before the [p, v] part,
  /// whose prior covariance it needs.
  template <int M>
  void update_held_acceleration(const kalman::Mat<M, 6>& H, const kalman::Innovation<M>& in);
  /// Returns the velocity's linear map A (v_after - v_body = A (v_before -
  /// v_body)), or none when the velocity after is unknown again.
  static std::optional<Eigen::Matrix3d> impact(const BallisticFilterOptions& o, const ImpactLaw& law, BallisticState& s,
                     const std::optional<StrikingBody>& body);
  void propagate_mode(int j, double dt);
  /// The mode transition probabilities over dt (exp of the chain's generator).
  Eigen::Matrix<double, kMaxModes, kMaxModes> transitions(double dt) const;
  void mix(double dt);
  void combine();
  /// The moment-matched mixture of the models marked included.
  BallisticState mixture(const std::array<bool, kMaxModes>& included) const;
  /// Mode probabilities times the likelihoods (log), floored and normalised.
  void weigh(const std::array<double, kMaxModes>& log_likelihood);
  /// Whether mode j's validation region takes part in the gate.
  bool gates(int j) const;
  /// Floor on every mode's probability (HeldModelOptions::min_probability;
  /// 1e-4 without the held mode).
  double min_probability() const { return held_mode_ >= 0 ? o_.held.min_probability : 1e-4; }
  BallisticFilterOptions o_;
  int modes_ = 1, held_mode_ = -1, quiet_mode_ = -1;
  std::array<Kind, kMaxModes> kind_{};
  std::array<double, kMaxModes> accel_sigma_{};
  BallisticState s_;                         // the estimate (the mixture of the models)
  std::array<BallisticState, kMaxModes> m_;  // each model's state
  std::array<double, kMaxModes> mu_{1.0, 0.0, 0.0};
  HeldAcceleration held_a_;
};

}  // namespace vigil
