#include "vigil/attention/window_moments.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>

#include "vigil/attention/free_segments.h"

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

// Adds n contiguous samples p[0, n), of indices k_base + i, to the sums.
// `t` is the threshold broadcast to 16 bytes, built once per window (per
// row it would cost a store-forwarding stall each time).
inline void add_contiguous(const std::uint8_t* p, int n, int k_base, std::uint8_t threshold,
                           [[maybe_unused]] const ThresholdVector& t, RowSums& s) {
  int i = 0;
#if defined(__SSE2__)
  // v >= t  <=>  max(v, t) == v, for unsigned bytes (SSE2 has no unsigned
  // compare, but has an unsigned max).
  for (; i + 16 <= n; i += 16) {
    const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + i));
    const unsigned mask = static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(v, t), v)));
    if (mask == 0) continue;  // the common case: background
    const int k = k_base + i;
    add_byte(s, mask & 0xffu, k);
    add_byte(s, mask >> 8, k + 8);
    if (s.k_first < 0) s.k_first = k + std::countr_zero(mask);
    s.k_last = k + 31 - std::countl_zero(mask);
  }
#endif
  for (; i < n; ++i) {
    if (p[i] >= threshold) {
      const std::int64_t k = k_base + i;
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
inline RowSums row_sums(const std::uint8_t* row, int k0, int k1, int step, std::uint8_t threshold,
                        const ThresholdVector& t) {
  RowSums s;
  if (step == 1) {
    add_contiguous(row + k0, k1 - k0, k0, threshold, t, s);
    return s;
  }
  constexpr int kChunk = 256;
  std::uint8_t buffer[kChunk];
  for (int k = k0; k < k1; k += kChunk) {
    const int n = std::min(kChunk, k1 - k);
    const std::uint8_t* q = row + static_cast<std::ptrdiff_t>(k) * step;
    for (int i = 0; i < n; ++i, q += step) buffer[i] = *q;
    add_contiguous(buffer, n, k, threshold, t, s);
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

BlobMoments window_moments(const ImageView& image, const PixelRect& window, int step,
                           std::uint8_t threshold, std::span<const PixelRect> excised) {
  BlobMoments m;
  step = std::max(step, 1);
  m.step = step;
  const PixelRect c = window.intersect(PixelRect{0, 0, image.width, image.height});
  if (c.empty() || image.data == nullptr) return m;

  // The sample grid: nx x ny samples, centred in the clipped window.
  const int nx = (c.width() + step - 1) / step;
  const int ny = (c.height() + step - 1) / step;
  const int gx0 = c.x0 + ((c.width() - 1) - (nx - 1) * step) / 2;
  const int gy0 = c.y0 + ((c.height() - 1) - (ny - 1) * step) / 2;

  // Window sums in sample indices (k, j): at most nx^3 ny, far below 2^63
  // for any window under 40 000 samples a side.
#if defined(__SSE2__)
  const ThresholdVector tv = _mm_set1_epi8(static_cast<char>(threshold));
#else
  const ThresholdVector tv{};
#endif
  std::int64_t n = 0, sk = 0, sj = 0, skk = 0, sjj = 0, skj = 0;
  long examined = 0;
  int k_min = nx, k_max = -1, j_min = ny, j_max = -1;

  for (int j = 0; j < ny; ++j) {
    const int y = gy0 + j * step;
    const std::uint8_t* row = image.row(y) + gx0;  // sample k of this row: row[k * step]
    attention_detail::for_each_free_segment(y, c.x0, c.x1, excised, [&](int a, int b) {
      const int k0 = first_sample_at_or_after(a, gx0, step);
      const int k1 = std::min(nx, first_sample_at_or_after(b, gx0, step));
      if (k1 <= k0) return;
      examined += k1 - k0;
      const RowSums r = row_sums(row, k0, k1, step, threshold, tv);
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
  if (n == 0) return m;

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

  // Contact with excised pixels: look at the ring of samples just outside
  // each excised rectangle (the nearest ones, within one step of it). Only
  // a perimeter is read, so this costs little beside the main pass.
  for (const PixelRect& e : excised) {
    if (m.touches_excised) break;
    const PixelRect r = e.intersect(c);
    if (r.empty()) continue;
    const int ka = first_sample_at_or_after(r.x0, gx0, step) - 1;  // ring column left of r
    const int kb = first_sample_at_or_after(r.x1, gx0, step);      // ring column right of r
    const int ja = first_sample_at_or_after(r.y0, gy0, step) - 1;
    const int jb = first_sample_at_or_after(r.y1, gy0, step);
    auto bright_free = [&](int k, int j) {
      if (k < 0 || k >= nx || j < 0 || j >= ny) return false;
      const int x = gx0 + k * step;
      const int y = gy0 + j * step;
      return image.at(x, y) >= threshold && !inside_any(x, y, excised);
    };
    for (int j = ja; j <= jb && !m.touches_excised; ++j) {
      m.touches_excised = bright_free(ka, j) || bright_free(kb, j);
    }
    for (int k = ka + 1; k < kb && !m.touches_excised; ++k) {
      m.touches_excised = bright_free(k, ja) || bright_free(k, jb);
    }
  }
  return m;
}

}  // namespace vigil
