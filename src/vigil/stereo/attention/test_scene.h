#pragma once
// Synthetic grey images for the attention tests and benchmark: dark noisy
// backgrounds, exactly rasterised shapes (whose moments a test can compute
// independently) and shaded, anti-aliased, motion-blurred balls (what a
// camera sees). Header-only and not part of vigil_core: only *_test.cc and
// *_benchmark.cc include it.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "vigil/stereo/attention/image_view.h"

namespace vigil::attention_testing {

// An owned 8-bit image; rows may be padded (stride > width) so that tests
// exercise the stride.
struct TestImage {
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;
  std::vector<std::uint8_t> pixels;

  TestImage() = default;
  TestImage(int w, int h, std::uint8_t value = 0, int padding = 0)
      : width(w), height(h), stride(w + padding), pixels(static_cast<std::size_t>(stride) * h, value) {}

  std::uint8_t& at(int x, int y) { return pixels[static_cast<std::size_t>(y * stride + x)]; }
  std::uint8_t at(int x, int y) const { return pixels[static_cast<std::size_t>(y * stride + x)]; }
  ImageView view() const { return {pixels.data(), width, height, stride}; }
};

inline std::uint8_t clamp_u8(double v) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0l, 255l));
}

// Gaussian noise around `mean`, clipped to [0, 255].
inline void fill_noise(TestImage& img, double mean, double sigma, std::mt19937& rng) {
  std::normal_distribution<double> noise(mean, sigma);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) img.at(x, y) = clamp_u8(noise(rng));
}

// Sets every pixel whose centre (x, y) satisfies inside(x, y) to value.
template <typename Inside>
void paint_if(TestImage& img, std::uint8_t value, Inside&& inside) {
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      if (inside(static_cast<double>(x), static_cast<double>(y))) img.at(x, y) = value;
}

inline void paint_disc(TestImage& img, double cx, double cy, double r, std::uint8_t value) {
  paint_if(img, value, [&](double x, double y) { return (x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r; });
}

// Ellipse with semi-axes a (along angle theta) and b.
inline void paint_ellipse(TestImage& img, double cx, double cy, double a, double b, double theta,
                          std::uint8_t value) {
  const double c = std::cos(theta), s = std::sin(theta);
  paint_if(img, value, [&](double x, double y) {
    const double u = (x - cx) * c + (y - cy) * s;
    const double v = -(x - cx) * s + (y - cy) * c;
    return (u * u) / (a * a) + (v * v) / (b * b) <= 1.0;
  });
}

inline void paint_rect(TestImage& img, const PixelRect& r, std::uint8_t value) {
  for (int y = std::max(r.y0, 0); y < std::min(r.y1, img.height); ++y)
    for (int x = std::max(r.x0, 0); x < std::min(r.x1, img.width); ++x) img.at(x, y) = value;
}

// A white ball as a camera sees it: Lambertian shading lit from the camera
// (bright centre, darker rim), anti-aliased by 4 x 4 supersampling, and
// moved by (blur_dx, blur_dy) px during the exposure (16 time samples), so
// the result is the time average. (cx, cy) is the centre at mid-exposure.
// Composited over what is already in the image.
inline void render_ball(TestImage& img, double cx, double cy, double r, double peak = 250.0,
                        double blur_dx = 0.0, double blur_dy = 0.0) {
  const bool moving = blur_dx != 0.0 || blur_dy != 0.0;
  const int n_time = moving ? 16 : 1;
  const double reach = r + 0.5 * std::hypot(blur_dx, blur_dy) + 1.0;
  const int x0 = std::max(0, static_cast<int>(std::floor(cx - reach)));
  const int x1 = std::min(img.width, static_cast<int>(std::ceil(cx + reach)) + 1);
  const int y0 = std::max(0, static_cast<int>(std::floor(cy - reach)));
  const int y1 = std::min(img.height, static_cast<int>(std::ceil(cy + reach)) + 1);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      const double bg = img.at(x, y);
      double sum = 0.0;
      int n = 0;
      for (int t = 0; t < n_time; ++t) {
        const double f = moving ? (t + 0.5) / n_time - 0.5 : 0.0;
        const double bx = cx + f * blur_dx, by = cy + f * blur_dy;
        for (int sy = 0; sy < 4; ++sy) {
          for (int sx = 0; sx < 4; ++sx) {
            const double px = x - 0.5 + (sx + 0.5) / 4.0 - bx;
            const double py = y - 0.5 + (sy + 0.5) / 4.0 - by;
            const double d2 = (px * px + py * py) / (r * r);
            // Facing the camera, the surface normal's z is sqrt(1 - d^2).
            sum += d2 <= 1.0 ? peak * (0.55 + 0.45 * std::sqrt(1.0 - d2)) : bg;
            ++n;
          }
        }
      }
      img.at(x, y) = clamp_u8(sum / n);
    }
  }
}

// The benchmark's stereo field: two cameras of 1280 x 1024, each seeing two
// shaded white balls of radius ~12 px (one of them slightly blurred) on a
// dark noisy background, and a few distractors (a lamp reflection, a white
// line, specks) away from the balls.
struct SceneBall {
  double cx_px, cy_px, radius_px, blur_dx_px, blur_dy_px;
};
struct StereoScene {
  TestImage image[2];
  SceneBall balls[2][2];  // [camera][ball]
};
inline StereoScene make_stereo_scene(std::uint32_t seed, int width = 1280, int height = 1024) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StereoScene s;
  for (int c = 0; c < 2; ++c) {
    TestImage& img = s.image[c];
    img = TestImage(width, height);
    fill_noise(img, 24.0, 7.0, rng);
    // The balls in the middle of the frame; the second moves (blur).
    s.balls[c][0] = {0.40 * width + 30 * u(rng), 0.45 * height + 30 * u(rng), 12.0 + u(rng), 0.0, 0.0};
    s.balls[c][1] = {0.62 * width + 30 * u(rng), 0.35 * height + 30 * u(rng), 11.0 + u(rng), 6.0, -3.0};
    for (const SceneBall& b : s.balls[c]) render_ball(img, b.cx_px, b.cy_px, b.radius_px, 250.0, b.blur_dx_px, b.blur_dy_px);
    // Distractors, far from the balls.
    paint_rect(img, PixelRect{80, 900, 110, 908}, 230);                   // a lamp's reflection
    paint_rect(img, PixelRect{width - 300, 80, width - 40, 84}, 200);      // a white line
    render_ball(img, 0.15 * width, 0.2 * height, 30.0, 180.0);            // something big and round
    for (int k = 0; k < 20; ++k) {                                         // specks
      img.at(static_cast<int>(u(rng) * width), height - 1 - static_cast<int>(u(rng) * 60)) = 255;
    }
  }
  return s;
}

}  // namespace vigil::attention_testing
