#pragma once
// Is what a window saw one whole ball? (paper section 3.1.1)
//
// A single white ball against a dark background thresholds to a filled disc,
// or, moving during the exposure, to a disc smeared along its image velocity
// (a "stadium" of length L = the blur). Its moments are predictable:
//
//   area      A ~ pi r^2 + 2 r L
//   moments   along the blur  lambda_1 ~ r^2 / 4 + L^2 / 12
//             across it       lambda_2 ~ r^2 / 4
//   compactness  A / (4 pi sqrt(lambda_1 lambda_2))  = 1 for any filled
//             ellipse and ~0.95 for a stadium, less for anything spread out
//
// where lambda are the eigenvalues of the area-normalised central second
// moment matrix [[mu20, mu11], [mu11, mu02]]. The paper discards a window
// when the eigenvalue ratio leaves a band around 1 or the principal axis has
// an implausible orientation; two balls merged in one window fail that. The
// tests below are that test, made aware of the expected blur, plus an area
// band relative to the expected ball and the compactness, which catch what
// the ratio alone misses (four balls in a square are isotropic; a ball cut in
// half by an occluder is compact but small).
//
// Every failure leads to the same action (no measurement; the observer
// predicts), but the verdict says why, for the window manager's growth rule,
// for counters and for the user.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>

#include "vigil/stereo/attention/window_moments.h"

namespace vigil {

enum class WindowVerdict {
  kValid,      // one whole ball: its centroid is a measurement
  kEmpty,      // too little is bright: the ball is not in the window (or not in the image)
  kNotABall,   // bright, but not shaped like one ball: merged balls, a distractor
  kTruncated,  // a ball cut by the window, the image edge, an excised window or an occluder
};

/// "valid", "empty", "not_a_ball", "truncated".
const char* to_string(WindowVerdict verdict);
/// The inverse of to_string; nothing for any other text.
std::optional<WindowVerdict> window_verdict_from_string(std::string_view text);

struct BallnessLimits {
  /// Less bright area than this (full-resolution pixels) is an empty window:
  /// isolated noise pixels and specular glints stay below it. A ball of
  /// radius 2 px already has ~12 px.
  double min_area_px = 10.0;
  /// Less than this fraction of the expected ball's area is empty too: a
  /// speck of noise or a glint, not a hidden ball (a hidden ball leaves more
  /// or is gone). Keeps "empty" meaning "not here" for the window manager.
  double empty_area_ratio = 0.1;
  /// Band for the area relative to the expected ball image A (formula above).
  /// Below: part of the ball is hidden (an occluder, a shadow). Above: more
  /// than one ball, or something bigger. The band is wide because the
  /// expected radius comes from a predicted depth, and thresholding a shaded
  /// ball shaves a little off its rim.
  double min_area_ratio = 0.5;
  double max_area_ratio = 1.7;
  /// lambda_1 / lambda_2 of a still ball, at most. A thresholded disc of
  /// radius >= 4 px reads below 1.25 at full resolution; sampling with a
  /// large step adds noise, so the bound loosens by ratio_slack_per_sample
  /// divided by the square root of the number of bright samples (the noise
  /// of a ratio of sample variances falls that way).
  double max_eigen_ratio = 1.35;
  double ratio_slack_per_sample = 2.5;
  /// With a blur of L px the expected ratio is 1 + L^2 / (3 r^2); it is
  /// multiplied by the same band.
  ///
  /// Orientation: a blob more elongated than this ratio must lie along the
  /// blur direction when that is known, within max_orientation_error_rad.
  /// Below it the principal axis is mostly noise and is not tested.
  double orientation_test_ratio = 1.3;
  double max_orientation_error_rad = 0.35;  // 20 degrees
  /// Area / (4 pi sqrt(lambda_1 lambda_2)) at least this (1 for an ellipse).
  double min_compactness = 0.8;
  /// With fewer bright samples the shape tests (ratio, orientation,
  /// compactness) say nothing and are skipped; area and edge tests remain.
  long min_shape_samples = 12;

  /// Checks ranges; on failure says which limit, its value and the rule.
  bool IsValid(std::string* error) const;
};

/// The expected shape of the ball in this window. radius_px <= 0 means
/// unknown: the area band is then not applied.
struct ExpectedBall {
  double radius_px = 0.0;
  double blur_px = 0.0;  // length of the smear during the exposure, >= 0
  /// Unit direction of the smear in the image; zero when unknown (then only
  /// the ratio band, widened by the blur, applies).
  Eigen::Vector2d blur_direction = Eigen::Vector2d::Zero();
};

/// The smear's direction for ExpectedBall: the unit image velocity when
/// the velocity is known well enough for judge()'s orientation check (its
/// 2-sigma error across the motion within max_orientation_error_rad), zero
/// otherwise. A fresh track's velocity is a guess (4 m/s 1-sigma): checking
/// a blob's elongation against it rejected a thrown ball's smear as "not a
/// ball" in the fields after its acquisition (mocap's throw at 19.0 s).
Eigen::Vector2d known_blur_direction(const Eigen::Vector2d& image_velocity, const Eigen::Matrix2d& image_velocity_cov,
                                     double max_orientation_error_rad);

/// Eigen-decomposition of the area-normalised second moments.
struct MomentShape {
  double lambda_major_px2 = 0.0;
  double lambda_minor_px2 = 0.0;
  double major_axis_rad = 0.0;  // angle of the major axis from +x, in (-pi/2, pi/2]
  double ratio() const;          // major / minor; +inf when minor is 0 and major is not
  double compactness(double area_px) const;  // area / (4 pi sqrt(major * minor))
};
MomentShape moment_shape(const BlobMoments& m);

/// The verdict on one window's moments, testing in this order: empty
/// (area < min_area_px); truncated (touches the window, image or an excised
/// window); empty (area < empty_area_ratio of the expected ball); area above
/// the band: not a ball; area below the band: truncated (a ball partly
/// hidden); then the shape tests: not a ball.
WindowVerdict judge(const BlobMoments& moments, const BallnessLimits& limits, const ExpectedBall& expected);
/// Shorthand for a still ball of known radius.
WindowVerdict judge(const BlobMoments& moments, const BallnessLimits& limits, double expected_radius_px);

/// The centroid's error (the paper's sensor noise n_S(rho): non-decreasing
/// in the window size, constant for windows small enough to be read at full
/// resolution). Its main term is the quantisation of the blob's rim by the
/// sampling grid: each of the ~2 pi r / s samples in the rim band is in or
/// out depending on where the grid falls (an error of variance ~1/12 sample,
/// at a distance ~r from the centre), and the centroid divides their sum by
/// ~pi r^2 / s^2 samples, which gives a variance of about
///
///   sigma_q^2 = s^3 / (12 pi r)        (per axis; s = step, r = blob radius)
///
/// so the error grows as s^1.5 (the paper's affine sigma_0 + sigma_1 rho is
/// its tangent) and falls for larger balls. r is taken from the blob's own
/// area, r = sqrt(m00 / pi). On thresholded shaded discs of radius 3 to 18 px
/// at steps 1 to 8 with random grid phase, the RMS error is 0.6 to 1.2 times
/// sigma_q (window_moments_test checks it stays below the model).
struct CentroidNoise {
  /// At full resolution and beyond quantisation: image noise and threshold
  /// jitter moving the rim.
  double sigma0_px = 0.05;
  /// Safety factor on sigma_q, covering the worst grid phases measured.
  double quantisation_gain = 1.25;
};

/// One-sigma error of the centroid per axis, in pixels.
double centroid_sigma_px(const BlobMoments& moments, const CentroidNoise& noise = {});

/// A ball cut by the image border (entering or leaving the view): its
/// visible part is a circular segment, whose centroid lies inside the image
/// and away from the ball's centre, so it fails the ballness test as
/// truncated. With the radius known from the predicted depth, the centre
/// still follows from the visible part:
///   - across the border, from the far edge of the blob (the bright pixel
///     furthest from the border): centre = far edge - r - |d| L / 2 (the
///     smear along that axis), with the last bright pixel centre on average
///     half a pixel inside the disc's rim;
///   - along the border, from the centroid (a segment cut by a straight
///     line is symmetric about the centre's perpendicular).
/// The cut blob must still look like a ball's segment: touch exactly one
/// border, reach no other side of its window, span no more than the ball
/// (with blur) along and across the border, and have the area of the
/// segment its centre implies, within the ballness area band.
struct EdgeCutLimits {
  /// Less of the disc than this visible (area fraction): a sliver's extent
  /// says little, and a short bright streak at the border could be anything.
  double min_visible_fraction = 0.2;
  /// 1-sigma error of the expected radius, as a fraction of it (depth error
  /// of the prediction, the threshold shaving the rim): the across-border
  /// coordinate inherits it.
  double radius_sigma_fraction = 0.08;
  /// The last bright sample's centre lies this far inside the disc's rim at
  /// full resolution (half a pixel on average for a hard-edged disc, more
  /// where the shaded rim falls below the threshold). Measured on the
  /// renderer's re-entries (high, threshold 40, 4 ms blur): 0.8 px leaves the
  /// across-border error at the whole blobs' lamp bias (-0.3 px). With a
  /// sampling step s the grid adds (s - 1) / 2.
  double rim_inset_px = 0.8;
};

struct EdgeCutBall {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Identity();
  double visible_fraction = 0.0;
};

/// The centre of a ball cut by one border of `frame` from the moments of
/// its visible part taken in `window` (full resolution or coarser), or
/// nothing when the blob is not such a segment (tests above). Needs
/// expected.radius_px > 0.
std::optional<EdgeCutBall> edge_cut_ball(const BlobMoments& moments, const ExpectedBall& expected,
                                         const PixelRect& window, const PixelRect& frame,
                                         const BallnessLimits& limits, const EdgeCutLimits& cut = {},
                                         const CentroidNoise& noise = {});

}  // namespace vigil
