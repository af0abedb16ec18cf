#include "vigil/stereo/attention/blob_isolation.h"

#include <algorithm>
#include <numeric>

namespace vigil {
namespace {

// One row's run of bright pixels, [x0, x1) in row y, and its component.
struct Run {
  int y = 0, x0 = 0, x1 = 0;
  int parent = 0;  // union-find over run indices
  std::uint8_t peak = 0;  // its brightest pixel
};

int find_root(std::vector<Run>& runs, int i) {
  while (runs[static_cast<std::size_t>(i)].parent != i) {
    Run& r = runs[static_cast<std::size_t>(i)];
    r.parent = runs[static_cast<std::size_t>(r.parent)].parent;  // path halving
    i = r.parent;
  }
  return i;
}

PixelRect grown(const PixelRect& r, int by) { return PixelRect{r.x0 - by, r.y0 - by, r.x1 + by, r.y1 + by}; }

// r cut back along one axis so that it no longer overlaps `keep`: along the
// axis where the overlap is thinner (a neighbour beside the ball overlaps
// its box in a sliver), from the side `keep` lies on. Empty when r lies
// inside keep's extent on both axes (a blob within the ball's own box).
PixelRect trimmed_off(PixelRect r, const PixelRect& keep) {
  const PixelRect o = r.intersect(keep);
  if (o.empty()) return r;
  const bool beside_x = r.x0 < keep.x0 || r.x1 > keep.x1;
  const bool beside_y = r.y0 < keep.y0 || r.y1 > keep.y1;
  const bool cut_x = beside_x && (!beside_y || o.width() <= o.height());
  if (cut_x) {
    if (r.x0 < keep.x0) r.x1 = keep.x0;
    else r.x0 = keep.x1;
  } else if (beside_y) {
    if (r.y0 < keep.y0) r.y1 = keep.y0;
    else r.y0 = keep.y1;
  } else {
    return PixelRect{};
  }
  return r;
}

}  // namespace

std::vector<PixelRect> other_blobs(const ImageView& image, const PixelRect& rect, std::uint8_t threshold,
                                   std::span<const PixelRect> excised, int halo_px, long max_pixels,
                                   std::uint8_t min_peak, bool exact_beside) {
  std::vector<PixelRect> out;
  if (image.empty()) return out;
  const PixelRect c = rect.intersect(PixelRect{0, 0, image.width, image.height});
  if (c.empty() || c.area() > max_pixels) return out;
  // Labelling by runs: a ball of radius r is 2r runs, not pi r^2 pixels, so
  // the union-find works on a few dozen items. Two runs in adjacent rows
  // belong together when they overlap or touch at a corner (8-connected).
  std::vector<Run> runs;
  std::size_t prev_begin = 0, prev_end = 0;
  std::vector<std::uint8_t> bright(static_cast<std::size_t>(c.width()));
  for (int y = c.y0; y < c.y1; ++y) {
    const std::uint8_t* row = image.row(y);
    for (int x = c.x0; x < c.x1; ++x) bright[static_cast<std::size_t>(x - c.x0)] = row[x] >= threshold;
    for (const PixelRect& e : excised) {
      if (y < e.y0 || y >= e.y1) continue;
      for (int x = std::max(e.x0, c.x0); x < std::min(e.x1, c.x1); ++x) bright[static_cast<std::size_t>(x - c.x0)] = 0;
    }
    const std::size_t row_begin = runs.size();
    for (int x = c.x0; x < c.x1;) {
      if (!bright[static_cast<std::size_t>(x - c.x0)]) {
        ++x;
        continue;
      }
      Run r;
      r.y = y;
      r.x0 = x;
      while (x < c.x1 && bright[static_cast<std::size_t>(x - c.x0)]) r.peak = std::max(r.peak, row[x++]);
      r.x1 = x;
      r.parent = static_cast<int>(runs.size());
      runs.push_back(r);
      for (std::size_t p = prev_begin; p < prev_end; ++p) {
        if (runs[p].x1 < r.x0 || runs[p].x0 > r.x1) continue;  // apart, even at a corner
        const int a = find_root(runs, static_cast<int>(p)), b = find_root(runs, static_cast<int>(runs.size() - 1));
        if (a != b) runs[static_cast<std::size_t>(std::max(a, b))].parent = std::min(a, b);
      }
    }
    prev_begin = row_begin;
    prev_end = runs.size();
  }
  if (runs.size() < 2) return out;

  struct Component {
    PixelRect box;
    long pixels = 0;
    std::uint8_t peak = 0;
  };
  std::vector<int> component_of(runs.size(), -1);
  std::vector<Component> comps;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const int root = find_root(runs, static_cast<int>(i));
    int& id = component_of[static_cast<std::size_t>(root)];
    if (id < 0) {
      id = static_cast<int>(comps.size());
      comps.push_back(Component{PixelRect{runs[i].x0, runs[i].y, runs[i].x1, runs[i].y + 1}, 0});
    }
    Component& k = comps[static_cast<std::size_t>(id)];
    k.pixels += runs[i].x1 - runs[i].x0;
    k.peak = std::max(k.peak, runs[i].peak);
    k.box.x0 = std::min(k.box.x0, runs[i].x0);
    k.box.x1 = std::max(k.box.x1, runs[i].x1);
    k.box.y1 = std::max(k.box.y1, runs[i].y + 1);
  }
  if (comps.size() < 2) return out;
  const auto largest = std::max_element(comps.begin(), comps.end(),
                                        [](const Component& a, const Component& b) { return a.pixels < b.pixels; });
  const PixelRect ball = grown(largest->box, halo_px);
  for (auto it = comps.begin(); it != comps.end(); ++it) {
    if (it == largest || it->peak < min_peak) continue;
    const PixelRect g = grown(it->box, halo_px);
    if (exact_beside && !g.intersect(ball).empty()) {
      // Beside the ball, within its box on one axis: a box cut back off the
      // ball's leaves most of the neighbour (a speck off the ball's corner),
      // and its ring then meets the ball, which reads as cut. The runs are
      // apart from the ball's at this threshold.
      const int id = static_cast<int>(it - comps.begin());
      const std::size_t first = out.size();
      for (std::size_t i = 0; i < runs.size(); ++i) {
        if (component_of[static_cast<std::size_t>(find_root(runs, static_cast<int>(i)))] != id) continue;
        const Run& r = runs[i];
        const auto strip = std::find_if(out.begin() + static_cast<long>(first), out.end(), [&](const PixelRect& o) {
          return o.x0 == r.x0 && o.x1 == r.x1 && o.y1 == r.y;
        });
        if (strip != out.end()) strip->y1 = r.y + 1;
        else out.push_back(PixelRect{r.x0, r.y, r.x1, r.y + 1});
      }
      continue;
    }
    const PixelRect r = trimmed_off(g, ball);
    if (!r.empty()) out.push_back(r);
  }
  return out;
}

}  // namespace vigil
