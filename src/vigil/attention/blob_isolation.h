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
// threshold separates such specks, but also cuts a ball's own dim,
// blurred ends from it: on the five-ball render the estimate's RMSE rose
// from 0.58 to 1.06 mm.)

#include <cstdint>
#include <span>
#include <vector>

#include "vigil/attention/image_view.h"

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
std::vector<PixelRect> other_blobs(const ImageView& image, const PixelRect& rect, std::uint8_t threshold,
                                   std::span<const PixelRect> excised = {}, int halo_px = 0,
                                   long max_pixels = 1 << 16);

}  // namespace vigil
