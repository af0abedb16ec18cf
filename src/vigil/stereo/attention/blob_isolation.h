#pragma once
// Keeps one ball's moments free of a neighbouring blob inside its window.
//
// A window's moments take every bright pixel in it: a distractor, a glint or
// another ball's rim that lies inside the window but apart from the ball
// pulls the centroid towards it (on the renders, a speck 10 px below a ball
// moved its centroid by 1.4 px, 4-8 mm in depth). The moments kernel reads
// rows, not blobs, so separation is done once, only where the window's
// bright pixels span more than one ball could: the pixels at `threshold`
// are split into 8-connected components, and every component but the
// largest (the ball, by its area) is returned as a rectangle to excise,
// trimmed so that it does not reach into the ball's own bounding box. The
// window manager labels at the support threshold: a neighbour that touches
// the ball there, if only through its dim rim, is one component with it and
// is left to the ballness test, as in the paper. (Labelling at the bright
// threshold instead separates such specks, but also cuts a ball's own dim,
// blurred ends from it: on the five-ball render the estimate's RMSE rose
// from 0.58 to 1.06 mm.) When the support level finds the ball alone, the
// window manager labels once more at the bright threshold
// (WindowOptions::bright_isolation) and excises only bright neighbours
// (min_peak) as their own runs (exact_beside): a speck whose dim rim
// touches the ball's is then apart from it, while the ball's own dim ends
// are never bright and never excised, and a rectangle beside the ball that
// holds none of the ball's pixels does not mark the ball as cut by an
// excision (BlobMoments::touches_excised).

#include <cstdint>
#include <span>
#include <vector>

#include "vigil/stereo/attention/image_view.h"

namespace vigil {

/// Rectangles to excise so that the largest 8-connected component of the
/// pixels >= threshold in `rect` (clipped to the image; pixels inside
/// `excised` are not read) is measured alone: every other component's
/// bounding box (half-open, full-resolution pixels) grown by `halo_px` (the
/// neighbour's dim rim, below the threshold but above a support threshold),
/// and cut back, along the axis where they overlap less, so that it does
/// not reach into the largest's box grown by as much. A component within
/// the largest's box on both axes is not returned. Empty when `rect` holds
/// fewer than two components, or more than `max_pixels` pixels.
/// Components whose brightest pixel is below `min_peak` are not returned.
/// `exact_beside`: a component whose (grown) box overlaps the largest's is
/// returned as its own runs instead (one rectangle per run of pixels >=
/// threshold, vertical strips of equal runs merged; the halo is not
/// added): all of it, and none of the largest's pixels.
std::vector<PixelRect> other_blobs(const ImageView& image, const PixelRect& rect, std::uint8_t threshold,
                                   std::span<const PixelRect> excised = {}, int halo_px = 0,
                                   long max_pixels = 1 << 16, std::uint8_t min_peak = 0,
                                   bool exact_beside = false);

}  // namespace vigil
