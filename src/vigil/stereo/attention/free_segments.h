#pragma once
// The parts of one image row that are not covered by any of a few excluded
// rectangles. Both the window moments (excised higher-priority windows) and
// the full-frame search (skipped windows) walk rows this way, so that the
// pixel loops themselves never test rectangles.
//
// Internal to the attention code.

#include <span>

#include "vigil/stereo/attention/image_view.h"

namespace vigil::attention_detail {

/// Calls f(a, b) for every maximal half-open interval [a, b) of [x0, x1) on
/// row y that no rectangle of `excluded` covers, left to right. Rectangles
/// not crossing row y, and empty ones, are ignored.
///
/// Cost: O(excluded.size()) per interval; meant for a handful of rectangles
/// (the other windows of one camera), not for hundreds.
template <typename F>
inline void for_each_free_segment(int y, int x0, int x1, std::span<const PixelRect> excluded, F&& f) {
  int x = x0;
  while (x < x1) {
    int stop = x1;
    bool inside = false;
    for (const PixelRect& r : excluded) {
      if (y < r.y0 || y >= r.y1 || r.x1 <= r.x0) continue;
      if (r.x0 <= x && x < r.x1) {
        // x is covered: resume after this rectangle (and test again, since
        // another one may start where this one ends).
        x = r.x1;
        inside = true;
        break;
      }
      if (r.x0 > x && r.x0 < stop) stop = r.x0;
    }
    if (inside) continue;
    f(x, stop);
    x = stop;
  }
}

}  // namespace vigil::attention_detail
