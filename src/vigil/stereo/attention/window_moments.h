#pragma once
// Early vision inside one attention window (paper section 2.2 and 3.1.1):
// threshold the pixels of a small rectangle and take the moments of the
// binary image, up to second order.
//
// Coordinates. Pixel (x, y) is centred at (x, y): the image spans
// [-0.5, width - 0.5] x [-0.5, height - 0.5]. This is OpenCV's convention and
// that of PinholeCamera::project, so a projected prediction and a measured
// centroid need no half-pixel shift between them.
//
// Subsampling. A window larger than the pixel budget is read on a grid of
// every `step`-th pixel in x and y. Each bright sample stands for step x step
// full-resolution pixels, so
//
//   m00 = step^2 * #bright samples                       (area, pixels)
//   c   = mean of the bright samples' own coordinates    (centroid)
//   mu  = covariance of those coordinates                (pixels^2)
//
// The samples' own coordinates are used, not the centres of the blocks they
// stand for: a regular grid of point samples estimates the centroid of a
// region without bias whatever the grid's phase, while block centres would
// shift it by up to half a step. The grid is centred in the window, so the
// margins left unread at the two ends of a row differ by at most one pixel.
//
// Second moments are normalised by the area: for a filled disc of radius r,
// mu20 = mu02 = r^2 / 4 and mu11 = 0. That makes them comparable across
// window sizes and steps, and with Blob (full_frame_search.h).
//
// Support moments. Optionally the same pass also takes the area and first
// moments at a second, lower threshold (just above the background noise),
// and the mean grey level of the samples below it (the window's own
// background). subpixel_centroid.h combines the two centroids into one
// without the binary centroid's lean towards the lit side of a shaded ball.
// The shape tests keep using the moments at `threshold`.

#include <cstdint>
#include <span>

#include "vigil/stereo/attention/image_view.h"

namespace vigil {

struct BlobMoments {
  double m00_px = 0.0;            // area of the bright pixels, full-resolution pixels
  double cx_px = 0.0;             // centroid; 0 when nothing is bright
  double cy_px = 0.0;
  double mu20_px2 = 0.0;          // central second moments / m00: var(x)
  double mu11_px2 = 0.0;          //   cov(x, y)
  double mu02_px2 = 0.0;          //   var(y)
  long bright_samples = 0;        // samples at or above the threshold
  long pixels_examined = 0;       // samples read (excised ones are not read)
  int step = 1;                   // sampling step the moments were taken with
  /// Bounding box of the bright samples, in full-resolution pixels
  /// (half-open; each sample covers [x, x + 1)). Empty when nothing is bright.
  PixelRect bright_bbox;
  /// A bright sample lies on the outermost sampled row or column of the
  /// window (after clipping to the image): the blob may continue beyond the
  /// window or the image edge, so its moments are those of a cut shape.
  bool touches_window_edge = false;
  /// A bright sample is next to (within one step of) an excised rectangle:
  /// the blob may continue into pixels given to another window.
  bool touches_excised = false;

  /// Support moments at the lower threshold (all zero when it is 0):
  /// samples >= support_threshold, their area and centroid (as above).
  std::uint8_t support_threshold = 0;
  long support_samples = 0;
  double support_m00_px = 0.0;
  double support_cx_px = 0.0;
  double support_cy_px = 0.0;
  /// A support sample lies on the window's outermost ring or next to an
  /// excised rectangle: the support blob may be cut (or hold a neighbour's
  /// rim), so its centroid is not that of one whole ball.
  bool support_touches = false;
  /// Mean grey level of the samples below support_threshold, DN; NaN when
  /// there were none.
  double background_dn = 0.0;
  long background_samples = 0;
};

/// Moments of the pixels >= threshold inside `window`, reading every
/// `step`-th pixel in x and y on a grid centred in the window, and not
/// reading pixels inside any rectangle of `excised`.
///
/// The window is clipped to the image first; a window outside the image
/// gives all zeros. Accumulation is in 64-bit integers over sample indices,
/// exact for any image size; step 1 uses SSE2 (16 pixels per compare) where
/// available.
///
/// @param image      8-bit grey image; must not be empty unless the window is.
/// @param window     half-open rectangle in image pixels.
/// @param step       >= 1; values < 1 are treated as 1.
/// @param threshold  a pixel is bright when its value >= threshold.
/// @param excised    rectangles whose pixels belong to other windows; may
///                   overlap each other and extend beyond the window.
/// @param support_threshold  0: no support moments; otherwise the lower
///                   threshold of the support moments, < threshold.
BlobMoments window_moments(const ImageView& image, const PixelRect& window, int step,
                           std::uint8_t threshold, std::span<const PixelRect> excised = {},
                           std::uint8_t support_threshold = 0);

}  // namespace vigil
