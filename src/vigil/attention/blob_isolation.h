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
// largest (the ball, by its area) is returned as a rectangle to excise, when
// that rectangle does not reach into the largest's own bounding box.
// A neighbour touching the ball is one component with it and is left to the
// ballness test, as in the paper.

#include <cstdint>
#include <span>
#include <vector>

#include "vigil/attention/image_view.h"

namespace vigil {

/// The bounding boxes (half-open, full-resolution pixels) of the 8-connected
/// components of pixels >= threshold in `rect` (clipped to the image; pixels
/// inside `excised` are not read), except the largest, and except those whose
/// box overlaps the largest's. Empty when `rect` holds fewer than two
/// components, or more than `max_pixels` pixels (the labels need one int per
/// pixel: the caller's focus rectangle is a ball's extent, a few thousand).
std::vector<PixelRect> other_blobs(const ImageView& image, const PixelRect& rect, std::uint8_t threshold,
                                   std::span<const PixelRect> excised = {}, long max_pixels = 1 << 16);

}  // namespace vigil
