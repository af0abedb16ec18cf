#pragma once
// The window manager: where to look for each ball in one camera image, how
// finely, and who owns the pixels where windows overlap (paper sections
// 3.1.2, 3.1.4, 3.1.5 and 4).
//
// Placement. The window is centred on the observer's prediction for the
// image's mid-exposure time (not on the last centroid), and is as large as
// the bound on the prediction error, so that within the noise model it
// cannot be empty (the paper's rho_{k-1} >= alpha (delta_{k-1} + tau_f nu_N),
// with the Kalman covariance standing in for the bound):
//
//   half_x = g^f (n_sigma sqrt(P_xx) + r + |d_x| L / 2),  likewise half_y
//
// where P is the covariance of the predicted pixel, r the ball's image
// radius, L the blur length along unit direction d (|d_x| = 1 when the
// direction is unknown), f the consecutive failed measurements and g the
// growth per failure (section 3.1.4: grow after failures; a valid
// measurement shrinks P and resets f). sqrt(P_xx), sqrt(P_yy) are the half
// sides of the bounding box of the n_sigma ellipse: it contains the whole
// ellipse, as the square of side sqrt(largest eigenvalue) would, with fewer
// pixels when the ellipse is axis-aligned. To that comes a dark margin of
// edge_margin_px + (step - 1) / 2: a ball on the bound's edge must not reach
// the window's outermost samples (which sit up to (step - 1) / 2 px inside
// the window), or it would read as truncated. The half sizes are clamped to
// [min_half_size_px, max_half_size_px]; Window::clamped says when the upper
// clamp removed the guarantee.
//
// Resolution. Each window may read at most pixel_budget pixels: the step is
// the smallest integer s with ceil(w / s) ceil(h / s) <= budget, on the
// window clipped to the image (pixels outside are never read, so a window
// half out of the frame keeps a finer grid).
//
// Priority and excision. Where windows overlap, the higher-priority window
// keeps the shared pixels and they are excised from the others' moments.
// Order: windows whose prediction lies in the image first, then the smaller
// (better tracked) window, by unclipped area. The paper ranked by size only
// and reports the failure this fixes: a ball that has left the frame keeps a
// window that, clipped at the image edge, still covers an in-view ball; if it
// wins the overlap it captures that ball's pixels and the out-of-frame ball
// is lost for good. Ranking by the unclipped size matters for the same
// reason: clipping makes the window of an out-of-frame ball look small.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "vigil/stereo/attention/ballness.h"
#include "vigil/stereo/attention/image_view.h"
#include "vigil/stereo/attention/subpixel_centroid.h"
#include "vigil/stereo/attention/window_moments.h"

namespace vigil {

/// What the observer asks for one ball in one camera image.
struct WindowRequest {
  int ball_id = -1;
  /// Predicted image position at mid-exposure (pixel centres at integer
  /// coordinates); may be outside the image.
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Identity();  // of the prediction
  double ball_radius_px = 0.0;    // expected image radius; <= 0: unknown
  double blur_px = 0.0;           // expected smear length during the exposure
  /// Unit image direction of the smear (the predicted image velocity);
  /// zero when unknown, then the blur margin is added on both axes.
  Eigen::Vector2d blur_direction = Eigen::Vector2d::Zero();
  int consecutive_failures = 0;   // measurements of this ball in this camera that failed in a row
};

struct WindowOptions {
  /// Half size in standard deviations of the prediction. 3 keeps the ball's
  /// centre inside the window for 98.9 % of 2-D Gaussian errors (the box
  /// holds more than the ellipse).
  double n_sigma = 3.0;
  /// A window never shrinks below a ball's own size plus this much: the
  /// ballness test needs dark pixels around the ball to see that it is whole.
  int min_half_size_px = 8;
  /// Dark pixels between the error bound (ball included) and the window's
  /// edge, at full resolution: the ball's thresholded rim can reach half a
  /// pixel beyond its radius, and the outermost column must stay dark.
  int edge_margin_px = 2;
  /// Beyond this the window would mostly buy coarser sampling and other
  /// balls' pixels; the full-frame search is the better tool then.
  int max_half_size_px = 192;
  /// Pixels read per window at most. The paper could afford 1200 in 1993;
  /// 4096 keeps a ball of radius 12 px at full resolution up to a prediction
  /// sigma of about 6 px, and still costs only a few microseconds.
  long pixel_budget = 4096;
  /// Half sizes grow by this factor per consecutive failure, at most
  /// max_growth_failures times: a margin for what the covariance does not
  /// know (an unmodelled bounce or hit) on top of its own growth.
  double growth_per_failure = 1.25;
  int max_growth_failures = 6;
  /// Rank in-frame predictions above out-of-frame ones. False gives the
  /// paper's size-only rule, kept to reproduce its failure in tests.
  bool in_frame_first = true;
  std::uint8_t threshold = 128;  // bright: value >= threshold
  /// Support threshold of the sub-pixel centroid (subpixel_centroid.h): just
  /// above the background's noise, so that noise alone (almost) never
  /// reaches it: the rig's cameras read 14 DN with 2 DN noise, and 24 is 5
  /// sigma above. 0, or a value >= threshold: the binary centroid at
  /// threshold (the paper's). Off here, on in StereoTrackerOptions (24 for
  /// the rig's 14 DN background), where the observer averages it down.
  std::uint8_t support_threshold = 0;
  /// Refocus: when bright samples lie outside the ball's own extent around
  /// the centroid (a glint or a neighbour's rim inside a large window), the
  /// ball is measured again in a rectangle of that extent (radius, half the
  /// blur and refocus_margin_px each side), at full resolution when the
  /// budget allows; the result replaces the first when its shape passes.
  /// Every bright pixel in a window pulls its centroid: after an impact the
  /// window is large and the moving glint on the robot's arm sits inside
  /// it, 2-3 px off with the support centroid, which extrapolates it too.
  /// When specks beside the ball pull the centroid so far that the focus
  /// rectangle cuts the ball, the focus is centred once more on what it saw.
  /// A window read coarsely (subsampled by the pixel budget) is refocused
  /// too, whether or not anything lay outside: the paper's
  /// resolution-for-area trade then pays the area only to find the ball,
  /// not in its centroid (at a step of 2 the coarse centroids of the
  /// renders were off by up to 1.8 px).
  bool refocus = true;
  double refocus_margin_px = 3.0;
  /// In a refocus at full resolution whose support-level labelling found
  /// the ball alone, label once more at the threshold and excise the
  /// neighbours there whose brightest pixel reaches
  /// bright_isolation_min_peak, as their own runs (blob_isolation.h): a
  /// speck off the ball's rim whose dim halo touches the ball's is one blob
  /// with it at the support level, and pulled the centroid by up to 0.9 px
  /// on the renders (cross: 4.5 mm in depth). Estimate / raw on the renders:
  /// cross 0.545 -> 0.519, five 0.850 -> 0.760 (1 kHz worst 88 -> 39 mm),
  /// high 0.522 -> 0.519, two 0.496 -> 0.495, mocap unchanged.
  bool bright_isolation = true;
  /// A ball's own dim, blurred ends that the threshold cuts off stay near
  /// it; a speck or a glint is bright. (Any value from 1 to 120 gave the
  /// same figures on the renders.)
  std::uint8_t bright_isolation_min_peak = 80;
  BallnessLimits ballness;
  CentroidNoise centroid_noise;

  /// Checks ranges; on failure says which option, its value and the rule.
  bool IsValid(std::string* error) const;
};

struct Window {
  int ball_id = -1;
  PixelRect rect;       // clipped to the image; empty when wholly outside it
  PixelRect unclipped;  // as sized, before clipping
  int step = 1;         // sampling step from the pixel budget
  bool predicted_in_frame = false;  // the predicted centre lies in the image
  bool clamped = false; // max_half_size_px cut the error-bound size
  int priority = 0;     // rank in the overlap order, 0 = first; unique per image
  /// Parts of this window owned by higher-priority windows (each inside rect).
  std::vector<PixelRect> excised;
  ExpectedBall expected;  // for the ballness test
};

struct WindowMeasurement {
  int ball_id = -1;
  WindowVerdict verdict = WindowVerdict::kEmpty;
  /// The centroid (filled whenever something was bright, but a measurement
  /// only when verdict is kValid): the sub-pixel centroid extrapolated to
  /// the background when the support moments allow it, else the binary one;
  /// its covariance from CentroidNoise.
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Identity();
  BlobMoments moments;
  /// The window lies wholly outside the image: nothing was read, the
  /// verdict is kEmpty, and the ball is out of the frame (not lost in it).
  bool out_of_frame = false;
  /// The ball is cut by the image border and the centroid is its centre
  /// inferred from the visible part (edge_cut_ball), not the blob's centroid.
  bool edge_cut = false;
  /// The centroid is extrapolated from two thresholds (subpixel_centroid).
  bool extrapolated = false;
  /// Measured again in the ball's own extent (WindowOptions::refocus).
  bool refocused = false;
  /// A blob apart from the ball inside that extent was excised
  /// (blob_isolation.h) in some refocus pass; that pass's read may still
  /// have been dropped (the first measurement then stays).
  bool isolated = false;
};

class WindowManager {
 public:
  /// Throws std::invalid_argument with WindowOptions::IsValid's message.
  explicit WindowManager(const WindowOptions& options = {});
  const WindowOptions& options() const { return options_; }

  /// Windows for one camera image of width x height, one per request and in
  /// the requests' order, with priorities and excisions set.
  std::vector<Window> place(std::span<const WindowRequest> requests, int width, int height) const;
  /// The same into caller storage: once `out` has held as many windows with
  /// as many excisions, this does not allocate.
  void place_into(std::span<const WindowRequest> requests, int width, int height,
                  std::vector<Window>& out) const;

  /// Thresholded moments and the verdict of every window, in their order.
  std::vector<WindowMeasurement> measure(const ImageView& image, std::span<const Window> windows) const;
  /// The same into caller storage (allocation-free once sized).
  void measure_into(const ImageView& image, std::span<const Window> windows,
                    std::vector<WindowMeasurement>& out) const;
  /// One window.
  WindowMeasurement measure_one(const ImageView& image, const Window& window) const;

  /// The half sizes (x, y) of a request's window before the edge margin and
  /// clamping (formula in the file comment).
  Eigen::Vector2d half_size_px(const WindowRequest& request) const;
  /// Smallest step s >= 1 with ceil(w / s) * ceil(h / s) <= budget (budget >= 1).
  static int step_for_budget(int width, int height, long budget);

 private:
  /// WindowOptions::refocus on a measurement of `window` (read in `inside`).
  void refocus(const ImageView& image, const Window& window, const PixelRect& inside, WindowMeasurement& m) const;
  WindowOptions options_;
};

}  // namespace vigil
