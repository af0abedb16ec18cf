#include "vigil/stereo/attention/full_frame_search.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <stdexcept>

#include "vigil/stereo/attention/free_segments.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vigil {
namespace {

// Runs of set bits in `mask` (bit i = pixel base + i is bright), given
// whether a run is already open from the pixels before `base`. An edge is a
// bit that differs from the one before it: XOR of the mask with itself
// shifted by one, the open run entering as bit -1. Edges alternate between
// run starts and run ends. Bits at and above the mask's valid length must be
// zero, so a run still open at a short (final) mask closes at its end.
template <typename Emit>
inline void runs_from_mask(std::uint64_t mask, int base, bool& open, int& start, Emit& emit) {
  std::uint64_t edges = mask ^ ((mask << 1) | static_cast<std::uint64_t>(open));
  while (edges != 0) {
    const int i = std::countr_zero(edges);
    edges &= edges - 1;
    if (open) {
      emit(start, base + i);
    } else {
      start = base + i;
    }
    open = !open;
  }
}

#if defined(__SSE2__)
// Bit i of the result: p[i] >= t, for 16 pixels (v >= t <=> max(v, t) == v
// for unsigned bytes; SSE2 has an unsigned max but no unsigned compare).
inline std::uint64_t bright16(__m128i v, __m128i t) {
  return static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(v, t), v)));
}
inline __m128i load16(const std::uint8_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); }

// Any of the n = 64 k pixels at p bright <=> their maximum is: one compare
// per 64 or 128 pixels, the rest are byte maxima that pipeline freely.
inline bool any_bright128(const std::uint8_t* p, __m128i t) {
  const __m128i a = _mm_max_epu8(_mm_max_epu8(load16(p), load16(p + 16)), _mm_max_epu8(load16(p + 32), load16(p + 48)));
  const __m128i b =
      _mm_max_epu8(_mm_max_epu8(load16(p + 64), load16(p + 80)), _mm_max_epu8(load16(p + 96), load16(p + 112)));
  return bright16(_mm_max_epu8(a, b), t) != 0;
}
inline bool any_bright64(const std::uint8_t* p, __m128i t) {
  return bright16(_mm_max_epu8(_mm_max_epu8(load16(p), load16(p + 16)), _mm_max_epu8(load16(p + 32), load16(p + 48))),
                  t) != 0;
}
inline std::uint64_t bright64(const std::uint8_t* p, __m128i t) {
  return bright16(load16(p), t) | (bright16(load16(p + 16), t) << 16) | (bright16(load16(p + 32), t) << 32) |
         (bright16(load16(p + 48), t) << 48);
}
#endif

// The threshold, also broadcast to a vector once per search: building the
// vector per row costs a store-forwarding stall (a byte stored, a word
// loaded) that showed as a sixth of the search's time.
struct Threshold {
  explicit Threshold(std::uint8_t v)
      : value(v)
#if defined(__SSE2__)
        ,
        vector(_mm_set1_epi8(static_cast<char>(v)))
#endif
  {
  }
  std::uint8_t value;
#if defined(__SSE2__)
  __m128i vector;
#endif
};

// Appends the runs [x0, x1) of pixels >= threshold in row[a, b), in order.
void scan_segment(const std::uint8_t* row, int a, int b, const Threshold& thr, std::vector<BlobSearchRun>& runs) {
  bool open = false;
  int start = 0;
  int x = a;
  const std::uint8_t threshold = thr.value;
  auto emit = [&](int x0, int x1) { runs.push_back({x0, x1, -1}); };
#if defined(__SSE2__)
  const __m128i t = thr.vector;
  for (;;) {
    if (!open) {
      // Background: nothing to carry, so skip dark stretches as fast as the
      // bytes arrive. This loop is nearly all of the search's time.
      while (x + 128 <= b && !any_bright128(row + x, t)) x += 128;
      if (x + 64 <= b && !any_bright64(row + x, t)) x += 64;
    }
    if (x + 64 > b) break;
    runs_from_mask(bright64(row + x, t), x, open, start, emit);
    x += 64;
  }
  if (x < b) {
    const int n = b - x;
    std::uint64_t mask = 0;
    int i = 0;
    for (; i + 16 <= n; i += 16) mask |= bright16(load16(row + x + i), t) << i;
    for (; i < n; ++i) mask |= static_cast<std::uint64_t>(row[x + i] >= threshold) << i;
    runs_from_mask(mask, x, open, start, emit);
    x = b;
  }
#else
  // Portable path: the same masks built a byte at a time.
  for (; x < b; x += 64) {
    const int n = std::min(64, b - x);
    std::uint64_t mask = 0;
    for (int i = 0; i < n; ++i) mask |= static_cast<std::uint64_t>(row[x + i] >= threshold) << i;
    runs_from_mask(mask, x, open, start, emit);
  }
#endif
  if (open) emit(start, b);
}

// Sum of k for k in [a, b) and of k^2, relative to origin o.
inline std::int64_t sum_k(std::int64_t a, std::int64_t b) { return (a + b - 1) * (b - a) / 2; }
inline std::int64_t sum_kk(std::int64_t a, std::int64_t b) {
  // sum_{k < b} k^2 - sum_{k < a} k^2, with sum_{k < m} k^2 = (m-1) m (2m-1) / 6.
  auto below = [](std::int64_t m) { return (m - 1) * m * (2 * m - 1) / 6; };
  return below(b) - below(a);
}

inline int find_root(std::vector<int>& parent, int l) {
  while (parent[l] != l) {
    parent[l] = parent[parent[l]];  // path halving
    l = parent[l];
  }
  return l;
}

}  // namespace

bool BlobSearchOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* name, double value, const char* rule) {
    if (error) *error = fmt::format("blob search option {} = {} is invalid: {}", name, value, rule);
    return false;
  };
  if (!(min_area_px >= 0)) return fail("min_area_px", min_area_px, "must be >= 0");
  if (!(max_area_px >= min_area_px)) return fail("max_area_px", max_area_px, "must be >= min_area_px");
  if (!(max_blobs >= 1)) return fail("max_blobs", max_blobs, "must be >= 1");
  if (connectivity != 4 && connectivity != 8) return fail("connectivity", connectivity, "must be 4 or 8");
  return true;
}

void find_blobs(const ImageView& image, const BlobSearchOptions& options, std::span<const PixelRect> skip,
                BlobSearchScratch& scratch, std::vector<Blob>& out, SearchStats* stats) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument("find_blobs: " + error);
  out.clear();
  SearchStats st;
  auto& previous = scratch.previous_;
  auto& current = scratch.current_;
  auto& parent = scratch.parent_;
  auto& sums = scratch.sums_;
  previous.clear();
  current.clear();
  parent.clear();
  sums.clear();
  if (image.empty()) {
    if (stats) *stats = st;
    return;
  }

  // A run on row y touches one on row y - 1 when their x ranges, widened by
  // one pixel for 8-connectivity (diagonal neighbours), overlap.
  const int reach = options.connectivity == 8 ? 1 : 0;
  const Threshold threshold(options.threshold);
  // One row: its runs, connected to those of the row above (`previous`,
  // which must hold row y - 1's runs, or nothing when that row is dark).
  auto process_row = [&](int y) {
    const std::uint8_t* row = image.row(y);
    current.clear();
    attention_detail::for_each_free_segment(y, 0, image.width, skip,
                                            [&](int a, int b) { scan_segment(row, a, b, threshold, current); });

    std::size_t k = 0;  // first run of the previous row that may still touch
    for (BlobSearchRun& r : current) {
      while (k < previous.size() && previous[k].x1 + reach <= r.x0) ++k;
      int label = -1;
      // Do not advance k past runs that may also touch the next run.
      for (std::size_t q = k; q < previous.size() && previous[q].x0 < r.x1 + reach; ++q) {
        const int l = find_root(parent, previous[q].label);
        if (label < 0) {
          label = l;
        } else if (l != label) {
          // Union by lower label: the root stays the component's first run in
          // raster order, which is what orders the output.
          const int lo = std::min(l, label), hi = std::max(l, label);
          parent[hi] = lo;
          label = lo;
        }
      }
      if (label < 0) {
        label = static_cast<int>(parent.size());
        parent.push_back(label);
        sums.push_back({0, 0, 0, 0, 0, 0, r.x0, y, r.x0, y, r.x1, y + 1});
      }
      r.label = label;
      // This run's moments, in closed form, relative to the label's origin.
      BlobSearchScratch::Sums& s = sums[label];
      const std::int64_t n = r.x1 - r.x0;
      const std::int64_t dy = y - s.oy;
      const std::int64_t sx = sum_k(r.x0 - s.ox, r.x1 - s.ox);
      s.n += n;
      s.sx += sx;
      s.sxx += sum_kk(r.x0 - s.ox, r.x1 - s.ox);
      s.sy += n * dy;
      s.syy += n * dy * dy;
      s.sxy += sx * dy;
      s.x0 = std::min(s.x0, r.x0);
      s.x1 = std::max(s.x1, r.x1);
      s.y1 = y + 1;  // rows come in order
      st.bright_pixels += n;
    }
    st.runs += static_cast<long>(current.size());
    std::swap(previous, current);
  };

  // Pixels read: all but the skipped ones.
  if (skip.empty()) {
    st.pixels_examined = static_cast<long>(image.width) * image.height;
  } else {
    for (int y = 0; y < image.height; ++y) {
      attention_detail::for_each_free_segment(y, 0, image.width, skip, [&](int a, int b) { st.pixels_examined += b - a; });
    }
  }

#if defined(__SSE2__)
  // Across rows only when the padding is small: a view into a wider image
  // (a region of interest) would read all the pixels beside it.
  const std::ptrdiff_t padding = image.stride_bytes - image.width;
  if (padding >= 0 && padding <= std::max<std::ptrdiff_t>(64, image.width / 8)) {
    // Most rows are dark. Rather than visit them one by one (the per-row
    // bookkeeping cost a fifth of the search), skip dark memory across rows,
    // 128 bytes at a time, from the start of the next unprocessed row to the
    // first block with a bright byte; every row before that block's row is
    // dark, and that row is processed in full. Row padding is read too (it
    // lies inside the allocation); a bright byte there only costs a visit to
    // its row. Rows with bright pixels are read twice, a small price.
    const std::uint8_t* base = image.data;
    const std::ptrdiff_t stride = image.stride_bytes;
    const std::ptrdiff_t end = (image.height - 1) * stride + image.width;
    int y = 0;
    while (y < image.height) {
      std::ptrdiff_t p = y * stride;
      while (p + 128 <= end && !any_bright128(base + p, threshold.vector)) p += 128;
      const bool found = p + 128 <= end;
      const int yb = std::min(image.height - 1, static_cast<int>(p / stride));
      if (yb > y) previous.clear();  // rows y .. yb - 1 are dark
      if (!found) {
        for (int r = yb; r < image.height; ++r) process_row(r);  // the last < 128 bytes
        break;
      }
      process_row(yb);
      y = yb + 1;
    }
  } else
#endif
  {
    for (int y = 0; y < image.height; ++y) process_row(y);
  }

  // Fold every label into its root. The root is the smallest label of its
  // set, so labels are visited after their roots were created; sums move to
  // the root's origin: with x = x' + d, sum x = sum x' + n d, sum x^2 =
  // sum x'^2 + 2 d sum x' + n d^2, sum x y = sum x' y' + dy sum x' +
  // dx sum y' + n dx dy.
  const int labels = static_cast<int>(parent.size());
  for (int l = 0; l < labels; ++l) {
    const int root = find_root(parent, l);
    if (root == l) {
      ++st.components;
      continue;
    }
    const BlobSearchScratch::Sums& a = sums[l];
    BlobSearchScratch::Sums& s = sums[root];
    const std::int64_t dx = a.ox - s.ox, dy = a.oy - s.oy;
    s.sxx += a.sxx + 2 * dx * a.sx + a.n * dx * dx;
    s.syy += a.syy + 2 * dy * a.sy + a.n * dy * dy;
    s.sxy += a.sxy + dy * a.sx + dx * a.sy + a.n * dx * dy;
    s.sx += a.sx + a.n * dx;
    s.sy += a.sy + a.n * dy;
    s.n += a.n;
    s.x0 = std::min(s.x0, a.x0);
    s.y0 = std::min(s.y0, a.y0);
    s.x1 = std::max(s.x1, a.x1);
    s.y1 = std::max(s.y1, a.y1);
  }

  for (int l = 0; l < labels; ++l) {
    if (parent[l] != l) continue;
    const BlobSearchScratch::Sums& s = sums[l];
    const double n = static_cast<double>(s.n);
    if (n < options.min_area_px || n > options.max_area_px) {
      ++st.rejected_by_area;
      continue;
    }
    const double mx = s.sx / n, my = s.sy / n;
    Blob b;
    b.area_px = n;
    b.cx_px = s.ox + mx;
    b.cy_px = s.oy + my;
    b.bbox = PixelRect{s.x0, s.y0, s.x1, s.y1};
    b.mu20_px2 = std::max(0.0, s.sxx / n - mx * mx);
    b.mu02_px2 = std::max(0.0, s.syy / n - my * my);
    b.mu11_px2 = s.sxy / n - mx * my;
    out.push_back(b);
  }

  if (static_cast<int>(out.size()) > options.max_blobs) {
    // Keep the largest, still in raster order.
    auto& order = scratch.order_;
    order.resize(out.size());
    for (std::size_t i = 0; i < out.size(); ++i) order[i] = static_cast<int>(i);
    const auto larger = [&](int i, int j) {
      return out[i].area_px != out[j].area_px ? out[i].area_px > out[j].area_px : i < j;
    };
    std::nth_element(order.begin(), order.begin() + options.max_blobs, order.end(), larger);
    order.resize(options.max_blobs);
    std::sort(order.begin(), order.end());
    for (int i = 0; i < options.max_blobs; ++i) out[i] = out[order[i]];  // order[i] >= i: safe in place
    st.dropped_over_max = static_cast<long>(out.size()) - options.max_blobs;
    out.resize(options.max_blobs);
  }
  if (stats) *stats = st;
}

std::vector<Blob> find_blobs(const ImageView& image, const BlobSearchOptions& options, std::span<const PixelRect> skip,
                             SearchStats* stats) {
  BlobSearchScratch scratch;
  std::vector<Blob> out;
  find_blobs(image, options, skip, scratch, out, stats);
  return out;
}

}  // namespace vigil
