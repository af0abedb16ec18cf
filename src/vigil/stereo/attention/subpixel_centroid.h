#pragma once
// The ball's centre from a window's two-level moments, without the lean of
// the thresholded centroid towards the lamp.
//
// Why the binary centroid leans. A rim pixel only partly covered by the ball
// reads background + c (S - background), c its coverage and S the ball's
// shading there. It passes a threshold T when c > (T - background) / (S -
// background): on the lit side of the rim (S high) at a lower coverage than
// on the shadow side. The lit side's rim therefore reaches further out, and
// motion blur, which spreads the coverage ramp over several pixels, scales
// that up. On the renderer's balls (threshold 40, background 14, rim 91 to
// 180 DN) this is -0.32 px mean towards the lamp, growing linearly with
// T - background; noise, anti-aliasing and perspective (the silhouette's
// centroid is not the centre's projection) add below 0.03 px.
//
// What does not help. Grey-level weights (v - background, clipped to a
// plateau level) make the lean worse: the lit rim's partial pixels saturate
// the clip, and the shading inside pulls further. A local plateau (the
// brightest neighbour) fails inside the ball, where the shading varies.
//
// The estimate. The lean is (to first order) proportional to the level the
// threshold sits above the background, so the centroid at the background
// level follows from the centroids at two thresholds by linear
// extrapolation:
//
//   c = c_s + k (c_s - c_t),   k = (s' - b) / (t' - s')
//
// with c_t, c_s the centroids of the samples >= threshold t and >= support
// threshold s (just above the noise), b the window's own background (mean
// of the samples below s) and t' = t - 1/2, s' = s - 1/2 the grey levels the
// rounded thresholds stand for. At the background level the binary mask is
// the set of pixels the ball touches at all, whose centroid is that of the
// silhouette grown by the same half pixel all round. Measured against the
// renderer's true projections (`two`, 1196 ball images): mean (-0.005,
// -0.055) px, against (0.062, -0.316) px for the binary centroid.
//
// The price is a little noise: the extrapolation weighs the two centroids
// by 1 + k and k, but their masks share all but a rim band, so most of
// their errors cancel (measured scatter: 1.1-1.2 times the binary
// centroid's).

#include <Eigen/Core>
#include <cstdint>

#include "vigil/stereo/attention/ballness.h"
#include "vigil/stereo/attention/window_moments.h"

namespace vigil {

struct SubpixelCentroid {
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
  /// 1-sigma per axis, from CentroidNoise; when support moments were asked
  /// for but unusable, with the binary centroid's lean added in quadrature.
  double sigma_px = 0.0;
  /// False: the binary centroid at the threshold, because there were no
  /// usable support moments (none taken; the support blob is cut by the
  /// window or an excision; no background samples; a background at or
  /// above the support threshold).
  bool extrapolated = false;
};

/// The centre of the blob whose two-level moments are `m` (taken with
/// `threshold` and m.support_threshold by window_moments).
SubpixelCentroid subpixel_centroid(const BlobMoments& m, std::uint8_t threshold, const CentroidNoise& noise = {});

}  // namespace vigil
