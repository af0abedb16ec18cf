#pragma once
// A read-only view of an 8-bit grey image in memory. The attention code works
// on these so that the core needs no image library: sources/images turns
// OpenCV matrices (files, videos, cameras) into views without copying.

#include <cstddef>
#include <cstdint>

namespace vigil {

struct ImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride_bytes = 0;  // bytes from one row to the next

  const std::uint8_t* row(int y) const { return data + y * stride_bytes; }
  std::uint8_t at(int x, int y) const { return row(y)[x]; }
  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
};

// An axis-aligned pixel rectangle, half-open: x in [x0, x1), y in [y0, y1).
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;

  int width() const { return x1 > x0 ? x1 - x0 : 0; }
  int height() const { return y1 > y0 ? y1 - y0 : 0; }
  long area() const { return static_cast<long>(width()) * height(); }
  bool empty() const { return width() == 0 || height() == 0; }
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
  PixelRect intersect(const PixelRect& o) const {
    PixelRect r{x0 > o.x0 ? x0 : o.x0, y0 > o.y0 ? y0 : o.y0, x1 < o.x1 ? x1 : o.x1,
                y1 < o.y1 ? y1 : o.y1};
    if (r.x1 < r.x0) r.x1 = r.x0;
    if (r.y1 < r.y0) r.y1 = r.y0;
    return r;
  }
  bool overlaps(const PixelRect& o) const { return !intersect(o).empty(); }
};

}  // namespace vigil
