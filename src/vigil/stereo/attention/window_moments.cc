#include "vigil/stereo/attention/window_moments.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <limits>

#include "vigil/stereo/attention/free_segments.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace vigil {
namespace {

// Sums over the bright samples of one row segment, in sample indices k
// (x = grid_x0 + k * step). Integers: exact, and cheaper than doubles.
struct RowSums {
  std::int64_t n = 0;    // bright samples
  std::int64_t sk = 0;   // sum of k
  std::int64_t skk = 0;  // sum of k^2
  int k_first = -1;      // first and last bright k, -1 when none
  int k_last = -1;
};

#if defined(__SSE2__)
// For every byte value b seen as a set of 8 bit positions i: how many bits
// are set, the sum of their i and of i^2. Sixteen pixels compare to one
// 16-bit mask; two look-ups then add all of them to the sums at once, so
// the cost per 16 pixels does not depend on how many are bright.
struct ByteBitSums {
  std::array<std::uint8_t, 256> count{};
  std::array<std::uint8_t, 256> sum_i{};    // <= 0+1+...+7 = 28
  std::array<std::uint8_t, 256> sum_ii{};   // <= 0+1+4+...+49 = 140
};
constexpr ByteBitSums make_byte_bit_sums() {
  ByteBitSums t;
  for (int b = 0; b < 256; ++b) {
    for (int i = 0; i < 8; ++i) {
      if (b & (1 << i)) {
        t.count[b] = static_cast<std::uint8_t>(t.count[b] + 1);
        t.sum_i[b] = static_cast<std::uint8_t>(t.sum_i[b] + i);
        t.sum_ii[b] = static_cast<std::uint8_t>(t.sum_ii[b] + i * i);
      }
    }
  }
  return t;
}
constexpr ByteBitSums kByteBitSums = make_byte_bit_sums();

// Adds the bits of `bits` (bit i = sample k0 + i is bright) to the sums:
// sum over set i of (k0 + i) = k0 c + s1, of (k0 + i)^2 = k0^2 c + 2 k0 s1 + s2.
inline void add_byte(RowSums& s, unsigned bits, std::int64_t k0) {
  const std::int64_t c = kByteBitSums.count[bits];
  const std::int64_t s1 = kByteBitSums.sum_i[bits];
  const std::int64_t s2 = kByteBitSums.sum_ii[bits];
  s.n += c;
  s.sk += k0 * c + s1;
  s.skk += k0 * k0 * c + 2 * k0 * s1 + s2;
}
#endif

#if defined(__SSE2__)
using ThresholdVector = __m128i;
#else
struct ThresholdVector {};
#endif

// The thresholds of one window, with their broadcast vectors, built once
// per window (per row they would cost a store-forwarding stall each time).
struct Thresholds {
  std::uint8_t bright = 0;   // the moments' threshold
  std::uint8_t support = 0;  // the support moments' (lower) threshold; 0: none
  ThresholdVector bright_v{};
  ThresholdVector support_v{};
};

// What a row segment adds for the support moments and the background.
struct SupportSums {
  RowSums s;                    // samples >= the support threshold (skk unused)
  std::int64_t dark_sum = 0;    // grey levels of the samples below it
};

// Adds n contiguous samples p[0, n), of indices k_base + i, to the sums;
// with kSupport also to the support sums and the background sum.
template <bool kSupport>
inline void add_contiguous(const std::uint8_t* p, int n, int k_base, const Thresholds& t, RowSums& s,
                           [[maybe_unused]] SupportSums& u) {
  int i = 0;
#if defined(__SSE2__)
  [[maybe_unused]] __m128i dark_acc = _mm_setzero_si128();
  // v >= t  <=>  max(v, t) == v, for unsigned bytes (SSE2 has no unsigned
  // compare, but has an unsigned max).
  for (; i + 16 <= n; i += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + i));
    const int k = k_base + i;
    if constexpr (kSupport) {
      // The support mask holds the bright one (support < bright), so a
      // block dark at the support level is background for both.
      const __m128i ge = _mm_cmpeq_epi8(_mm_max_epu8(v, t.support_v), v);
      dark_acc = _mm_add_epi64(dark_acc, _mm_sad_epu8(_mm_andnot_si128(ge, v), _mm_setzero_si128()));
      const unsigned lo = static_cast<unsigned>(_mm_movemask_epi8(ge));
      if (lo == 0) continue;
      add_byte(u.s, lo & 0xffu, k);
      add_byte(u.s, lo >> 8, k + 8);
      if (u.s.k_first < 0) u.s.k_first = k + std::countr_zero(lo);
      u.s.k_last = k + 31 - std::countl_zero(lo);
    }
    const unsigned mask = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(v, t.bright_v), v)));
    if (mask == 0) continue;  // the common case: background
    add_byte(s, mask & 0xffu, k);
    add_byte(s, mask >> 8, k + 8);
    if (s.k_first < 0) s.k_first = k + std::countr_zero(mask);
    s.k_last = k + 31 - std::countl_zero(mask);
  }
  if constexpr (kSupport) {
    alignas(16) std::int64_t lanes[2];
    _mm_store_si128(reinterpret_cast<__m128i*>(lanes), dark_acc);
    u.dark_sum += lanes[0] + lanes[1];
  }
#endif
  for (; i < n; ++i) {
    const std::int64_t k = k_base + i;
    if constexpr (kSupport) {
      if (p[i] < t.support) {
        u.dark_sum += p[i];
        continue;
      }
      ++u.s.n;
      u.s.sk += k;
      if (u.s.k_first < 0) u.s.k_first = static_cast<int>(k);
      u.s.k_last = static_cast<int>(k);
    }
    if (p[i] >= t.bright) {
      ++s.n;
      s.sk += k;
      s.skk += k * k;
      if (s.k_first < 0) s.k_first = static_cast<int>(k);
      s.k_last = static_cast<int>(k);
    }
  }
}

// Samples k in [k0, k1) of a row; the pixel of sample k is row[k * step].
// At full resolution the samples are contiguous. Subsampled, they are first
// gathered into a small buffer (a load and a store each), so that the same
// 16-at-a-time kernel counts them: three times faster than accumulating
// strided samples one by one.
template <bool kSupport>
inline RowSums row_sums(const std::uint8_t* row, int k0, int k1, int step, const Thresholds& t, SupportSums& u) {
  RowSums s;
  if (step == 1) {
    add_contiguous<kSupport>(row + k0, k1 - k0, k0, t, s, u);
    return s;
  }
  constexpr int kChunk = 256;
  std::uint8_t buffer[kChunk];
  for (int k = k0; k < k1; k += kChunk) {
    const int n = std::min(kChunk, k1 - k);
    const std::uint8_t* q = row + static_cast<std::ptrdiff_t>(k) * step;
    for (int i = 0; i < n; ++i, q += step) buffer[i] = *q;
    add_contiguous<kSupport>(buffer, n, k, t, s, u);
  }
  return s;
}

// First sample index k >= 0 whose coordinate origin + k * step is >= x.
inline int first_sample_at_or_after(int x, int origin, int step) {
  return x <= origin ? 0 : (x - origin + step - 1) / step;
}

bool inside_any(int x, int y, std::span<const PixelRect> rects) {
  for (const PixelRect& r : rects) {
    if (r.contains(x, y)) return true;
  }
  return false;
}

}  // namespace

namespace {

// The window pass, with or without the support moments.
template <bool kSupport>
BlobMoments moments_pass(const ImageView& image, const PixelRect& c, int step, const Thresholds& t,
                         std::span<const PixelRect> excised) {
  BlobMoments m;
  m.step = step;
  m.support_threshold = t.support;

  // The sample grid: nx x ny samples, centred in the clipped window.
  const int nx = (c.width() + step - 1) / step;
  const int ny = (c.height() + step - 1) / step;
  const int gx0 = c.x0 + ((c.width() - 1) - (nx - 1) * step) / 2;
  const int gy0 = c.y0 + ((c.height() - 1) - (ny - 1) * step) / 2;

  // Window sums in sample indices (k, j): at most nx^3 ny, far below 2^63
  // for any window under 40 000 samples a side.
  std::int64_t n = 0, sk = 0, sj = 0, skk = 0, sjj = 0, skj = 0;
  std::int64_t un = 0, usk = 0, usj = 0, dark_sum = 0;
  long examined = 0;
  int k_min = nx, k_max = -1, j_min = ny, j_max = -1;
  int uk_min = nx, uk_max = -1, uj_min = ny, uj_max = -1;

  for (int j = 0; j < ny; ++j) {
    const int y = gy0 + j * step;
    const std::uint8_t* row = image.row(y) + gx0;  // sample k of this row: row[k * step]
    attention_detail::for_each_free_segment(y, c.x0, c.x1, excised, [&](int a, int b) {
      const int k0 = first_sample_at_or_after(a, gx0, step);
      const int k1 = std::min(nx, first_sample_at_or_after(b, gx0, step));
      if (k1 <= k0) return;
      examined += k1 - k0;
      SupportSums u;
      const RowSums r = row_sums<kSupport>(row, k0, k1, step, t, u);
      if constexpr (kSupport) {
        dark_sum += u.dark_sum;
        if (u.s.n > 0) {
          un += u.s.n;
          usk += u.s.sk;
          usj += u.s.n * j;
          uk_min = std::min(uk_min, u.s.k_first);
          uk_max = std::max(uk_max, u.s.k_last);
          uj_min = std::min(uj_min, j);
          uj_max = std::max(uj_max, j);
        }
      }
      if (r.n == 0) return;
      n += r.n;
      sk += r.sk;
      skk += r.skk;
      sj += r.n * j;
      sjj += r.n * j * j;
      skj += r.sk * j;
      k_min = std::min(k_min, r.k_first);
      k_max = std::max(k_max, r.k_last);
      j_min = std::min(j_min, j);
      j_max = std::max(j_max, j);
    });
  }

  m.pixels_examined = examined;
  m.bright_samples = static_cast<long>(n);
  if constexpr (kSupport) {
    m.support_samples = static_cast<long>(un);
    m.background_samples = examined - static_cast<long>(un);
    m.background_dn = m.background_samples > 0 ? static_cast<double>(dark_sum) / m.background_samples
                                               : std::numeric_limits<double>::quiet_NaN();
    if (un > 0) {
      m.support_m00_px = static_cast<double>(un) * step * step;
      m.support_cx_px = gx0 + step * (static_cast<double>(usk) / static_cast<double>(un));
      m.support_cy_px = gy0 + step * (static_cast<double>(usj) / static_cast<double>(un));
      m.support_touches = uk_min == 0 || uj_min == 0 || uk_max == nx - 1 || uj_max == ny - 1;
    }
  }
  if (n > 0) {
    const double nd = static_cast<double>(n);
    const double mk = static_cast<double>(sk) / nd;
    const double mj = static_cast<double>(sj) / nd;
    const double s2 = static_cast<double>(step) * step;
    m.m00_px = nd * s2;
    m.cx_px = gx0 + step * mk;
    m.cy_px = gy0 + step * mj;
    m.mu20_px2 = std::max(0.0, static_cast<double>(skk) / nd - mk * mk) * s2;
    m.mu02_px2 = std::max(0.0, static_cast<double>(sjj) / nd - mj * mj) * s2;
    m.mu11_px2 = (static_cast<double>(skj) / nd - mk * mj) * s2;
    m.bright_bbox = PixelRect{gx0 + k_min * step, gy0 + j_min * step, gx0 + k_max * step + 1,
                              gy0 + j_max * step + 1};
    m.touches_window_edge = k_min == 0 || j_min == 0 || k_max == nx - 1 || j_max == ny - 1;
  }
  if (n == 0 && un == 0) return m;

  // Contact with excised pixels: look at the ring of samples just outside
  // each excised rectangle (the nearest ones, within one step of it). Only
  // a perimeter is read, so this costs little beside the main pass.
  const bool want_bright = n > 0, want_support = un > 0;
  for (const PixelRect& e : excised) {
    if ((m.touches_excised || !want_bright) && (m.support_touches || !want_support)) break;
    const PixelRect r = e.intersect(c);
    if (r.empty()) continue;
    const int ka = first_sample_at_or_after(r.x0, gx0, step) - 1;  // ring column left of r
    const int kb = first_sample_at_or_after(r.x1, gx0, step);      // ring column right of r
    const int ja = first_sample_at_or_after(r.y0, gy0, step) - 1;
    const int jb = first_sample_at_or_after(r.y1, gy0, step);
    auto visit = [&](int k, int j) {
      if (k < 0 || k >= nx || j < 0 || j >= ny) return;
      const int x = gx0 + k * step;
      const int y = gy0 + j * step;
      const std::uint8_t v = image.at(x, y);
      if (v < t.bright && (!kSupport || v < t.support)) return;
      if (inside_any(x, y, excised)) return;
      if (v >= t.bright) m.touches_excised = true;
      if (kSupport && v >= t.support) m.support_touches = true;
    };
    for (int j = ja; j <= jb; ++j) visit(ka, j), visit(kb, j);
    for (int k = ka + 1; k < kb; ++k) visit(k, ja), visit(k, jb);
  }
  return m;
}

}  // namespace

BlobMoments window_moments(const ImageView& image, const PixelRect& window, int step,
                           std::uint8_t threshold, std::span<const PixelRect> excised,
                           std::uint8_t support_threshold) {
  step = std::max(step, 1);
  const PixelRect c = window.intersect(PixelRect{0, 0, image.width, image.height});
  // A support threshold at or above the bright one would not be a support.
  const bool support = support_threshold > 0 && support_threshold < threshold;
  if (c.empty() || image.data == nullptr) {
    BlobMoments m;
    m.step = step;
    if (support) m.support_threshold = support_threshold;
    return m;
  }
  Thresholds t;
  t.bright = threshold;
#if defined(__SSE2__)
  t.bright_v = _mm_set1_epi8(static_cast<char>(threshold));
#endif
  if (!support) return moments_pass<false>(image, c, step, t, excised);
  t.support = support_threshold;
#if defined(__SSE2__)
  t.support_v = _mm_set1_epi8(static_cast<char>(support_threshold));
#endif
  return moments_pass<true>(image, c, step, t, excised);
}

}  // namespace vigil
