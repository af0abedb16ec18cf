#pragma once
// Every bright blob in a whole image: how the tracker (re)acquires balls it
// has no window for. The paper calls this "much too costly" for every field;
// here it is made as cheap as reading the image once, so that it can run
// when needed (start-up, a ball lost beyond what windows can recover) or on
// a slow schedule beside the windows.
//
// Method:
//  1. Skip dark memory 128 bytes at a time: the unsigned byte maximum of
//     eight 16-byte loads, compared once with the threshold, tells whether
//     any of the 128 pixels is bright. On a dark background that is nearly
//     all the work, and it runs at memory speed. The skip runs across row
//     ends, so dark rows cost no per-row bookkeeping; a row with a bright
//     block is then scanned 64 pixels at a time into a 64-bit mask, from
//     which the runs of bright pixels (start, end) follow by bit scans.
//  2. Connect runs with the previous row's (8- or 4-connectivity) and merge
//     their labels with a union-find (union by lower label, path halving).
//  3. Add each run's moments to its label in closed form (sums of x and x^2
//     over an interval), fold labels into their roots, and keep the blobs
//     whose area is in range.
//
// The result equals OpenCV's threshold(THRESH_BINARY at threshold - 1) +
// connectedComponentsWithStats: same components, areas, bounding boxes and
// centroids (full_frame_search_test checks this on random images). Pixel
// coordinates and normalised second moments are as in window_moments.h.

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "vigil/stereo/attention/image_view.h"

namespace vigil {

struct Blob {
  double cx_px = 0.0;
  double cy_px = 0.0;
  double area_px = 0.0;  // pixels in the component
  PixelRect bbox;        // half-open
  double mu20_px2 = 0.0; // central second moments / area
  double mu11_px2 = 0.0;
  double mu02_px2 = 0.0;
};

struct BlobSearchOptions {
  std::uint8_t threshold = 128;  // bright: value >= threshold
  /// Components outside [min_area_px, max_area_px] are dropped (counted in
  /// SearchStats). The defaults keep everything, like OpenCV.
  double min_area_px = 1.0;
  double max_area_px = std::numeric_limits<double>::infinity();
  /// When more blobs pass, the largest are kept: a flood of small specks
  /// (a bright floor, a lamp in view) must not bury the balls.
  int max_blobs = 256;
  int connectivity = 8;  // 8 or 4

  /// Checks ranges; on failure says which option, its value and the rule.
  bool IsValid(std::string* error) const;
};

struct SearchStats {
  long pixels_examined = 0;   // pixels read (not in a skip rectangle)
  long bright_pixels = 0;
  long runs = 0;              // horizontal runs of bright pixels
  long components = 0;        // connected components before the area filter
  long rejected_by_area = 0;
  long dropped_over_max = 0;  // passed the area filter but beyond max_blobs
};

/// A horizontal run of bright pixels [x0, x1) on one row, and its label
/// (internal to find_blobs; public only so that the scan can be a free
/// function).
struct BlobSearchRun {
  int x0, x1;
  int label;
};

/// Scratch reused between calls so that a warm search does not allocate.
class BlobSearchScratch {
 public:
  BlobSearchScratch() = default;

 private:
  friend void find_blobs(const ImageView&, const BlobSearchOptions&, std::span<const PixelRect>,
                         BlobSearchScratch&, std::vector<Blob>&, SearchStats*);
  struct Sums {
    // Integer sums of x, y, x^2, y^2, x y over the component's pixels, with
    // x and y measured from the component's first pixel so that they stay
    // small (exact, and no cancellation when forming central moments).
    std::int64_t n, sx, sy, sxx, syy, sxy;
    int ox, oy;  // origin of the sums
    int x0, y0, x1, y1;
  };
  std::vector<BlobSearchRun> previous_, current_;
  std::vector<int> parent_;
  std::vector<Sums> sums_;
  std::vector<int> order_;
};

/// All blobs of pixels >= options.threshold outside the `skip` rectangles
/// (pixels there are neither read nor bright: skip the windows that already
/// measured their balls). Blobs come in raster order of their first pixel.
/// Throws std::invalid_argument when options are invalid.
void find_blobs(const ImageView& image, const BlobSearchOptions& options, std::span<const PixelRect> skip,
                BlobSearchScratch& scratch, std::vector<Blob>& out, SearchStats* stats = nullptr);

/// The same with its own scratch; allocates.
std::vector<Blob> find_blobs(const ImageView& image, const BlobSearchOptions& options,
                             std::span<const PixelRect> skip = {}, SearchStats* stats = nullptr);

}  // namespace vigil
