#include "vigil/stereo/attention/window_manager.h"

#include "vigil/stereo/attention/blob_isolation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

namespace vigil {
namespace {

// Pixel coordinates beyond this are as good as infinitely far and are
// clamped before conversion to int (which would overflow).
constexpr double kFarAway_px = 1e7;

}  // namespace

bool WindowOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* name, double value, const char* rule) {
    if (error) *error = fmt::format("window option {} = {} is invalid: {}", name, value, rule);
    return false;
  };
  if (!(n_sigma > 0)) return fail("n_sigma", n_sigma, "must be > 0");
  if (!(min_half_size_px >= 1)) return fail("min_half_size_px", min_half_size_px, "must be >= 1");
  if (!(edge_margin_px >= 0)) return fail("edge_margin_px", edge_margin_px, "must be >= 0");
  if (!(max_half_size_px >= min_half_size_px))
    return fail("max_half_size_px", max_half_size_px, "must be >= min_half_size_px");
  if (!(pixel_budget >= 16)) return fail("pixel_budget", static_cast<double>(pixel_budget), "must be >= 16");
  if (!(growth_per_failure >= 1)) return fail("growth_per_failure", growth_per_failure, "must be >= 1");
  if (!(max_growth_failures >= 0)) return fail("max_growth_failures", max_growth_failures, "must be >= 0");
  if (!(threshold >= 1)) return fail("threshold", threshold, "must be >= 1 (0 makes every pixel bright)");
  std::string why;
  if (!ballness.IsValid(&why)) {
    if (error) *error = "window option ballness: " + why;
    return false;
  }
  if (!(centroid_noise.sigma0_px > 0)) return fail("centroid_noise.sigma0_px", centroid_noise.sigma0_px, "must be > 0");
  if (!(centroid_noise.quantisation_gain >= 0))
    return fail("centroid_noise.quantisation_gain", centroid_noise.quantisation_gain, "must be >= 0");
  return true;
}

WindowManager::WindowManager(const WindowOptions& options) : options_(options) {
  std::string error;
  if (!options_.IsValid(&error)) throw std::invalid_argument("WindowManager: " + error);
}

int WindowManager::step_for_budget(int width, int height, long budget) {
  if (width <= 0 || height <= 0) return 1;
  budget = std::max(budget, 1L);
  // ceil(w/s) ceil(h/s) >= w h / s^2, so no s below sqrt(w h / budget)
  // qualifies: start at its floor (rounding cannot move a square root by a
  // whole unit) and walk up, one or two steps.
  const double area = static_cast<double>(width) * height;
  int s = std::max(1, static_cast<int>(std::sqrt(area / static_cast<double>(budget))));
  auto samples = [&](int step) {
    return static_cast<long>((width + step - 1) / step) * ((height + step - 1) / step);
  };
  while (samples(s) > budget) ++s;
  return s;
}

Eigen::Vector2d WindowManager::half_size_px(const WindowRequest& q) const {
  const double r = std::max(0.0, q.ball_radius_px);
  const double blur = std::max(0.0, q.blur_px);
  const double dn = q.blur_direction.norm();
  const Eigen::Vector2d d = dn > 0 ? Eigen::Vector2d(q.blur_direction.cwiseAbs() / dn) : Eigen::Vector2d(1.0, 1.0);
  const double growth =
      std::pow(options_.growth_per_failure, std::clamp(q.consecutive_failures, 0, options_.max_growth_failures));
  Eigen::Vector2d h;
  for (int i = 0; i < 2; ++i) {
    h[i] = growth * (options_.n_sigma * std::sqrt(std::max(0.0, q.covariance_px2(i, i))) + r + 0.5 * blur * d[i]);
  }
  return h;
}

void WindowManager::place_into(std::span<const WindowRequest> requests, int width, int height,
                               std::vector<Window>& out) const {
  const PixelRect image{0, 0, std::max(width, 0), std::max(height, 0)};
  out.resize(requests.size());
  for (std::size_t i = 0; i < requests.size(); ++i) {
    const WindowRequest& q = requests[i];
    Window& w = out[i];
    w.ball_id = q.ball_id;
    w.excised.clear();
    w.expected.radius_px = q.ball_radius_px;
    w.expected.blur_px = q.blur_px;
    w.expected.blur_direction = q.blur_direction;

    const Eigen::Vector2d p = q.predicted_px;
    const Eigen::Vector2d h_raw = half_size_px(q);
    const bool finite = p.allFinite() && h_raw.allFinite();
    w.predicted_in_frame =
        finite && p.x() >= -0.5 && p.x() < width - 0.5 && p.y() >= -0.5 && p.y() < height - 0.5;
    if (!finite) {
      // No usable prediction: nothing to look at. (The caller should not
      // ask; if it does, the answer is an empty, out-of-frame window.)
      w.unclipped = w.rect = PixelRect{};
      w.clamped = false;
      w.step = 1;
      continue;
    }
    const double lo = options_.min_half_size_px, hi = options_.max_half_size_px;
    const double cx = std::clamp(p.x(), -kFarAway_px, kFarAway_px);
    const double cy = std::clamp(p.y(), -kFarAway_px, kFarAway_px);
    // The margin depends on the step and the step on the size: start at
    // full resolution and widen until the step settles (at most a couple of
    // rounds: the margin adds a few pixels to a window of dozens).
    int step = 1;
    for (int round = 0; round < 4; ++round) {
      const double margin = options_.edge_margin_px + (step - 1) / 2;
      const double hx = std::clamp(h_raw.x() + margin, lo, hi);
      const double hy = std::clamp(h_raw.y() + margin, lo, hi);
      w.clamped = h_raw.x() + margin > hi || h_raw.y() + margin > hi;
      // Every pixel whose centre is within (hx, hy) of the prediction.
      w.unclipped = PixelRect{static_cast<int>(std::ceil(cx - hx)), static_cast<int>(std::ceil(cy - hy)),
                              static_cast<int>(std::floor(cx + hx)) + 1, static_cast<int>(std::floor(cy + hy)) + 1};
      w.rect = w.unclipped.intersect(image);
      const int needed = step_for_budget(w.rect.width(), w.rect.height(), options_.pixel_budget);
      const bool settled = needed <= step;  // the margin already covers this step
      step = needed;
      if (settled) break;
    }
    w.step = step;
  }

  // Ranks: n is a handful of balls, so counting predecessors (O(n^2)) beats
  // sorting and needs no scratch.
  auto key = [&](std::size_t i) {
    const bool out_of_frame = options_.in_frame_first && !out[i].predicted_in_frame;
    return std::make_tuple(out_of_frame, out[i].unclipped.area(), out[i].ball_id, i);
  };
  for (std::size_t i = 0; i < out.size(); ++i) {
    int rank = 0;
    for (std::size_t j = 0; j < out.size(); ++j) rank += key(j) < key(i);
    out[i].priority = rank;
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    for (std::size_t j = 0; j < out.size(); ++j) {
      if (out[j].priority < out[i].priority && out[j].rect.overlaps(out[i].rect)) {
        out[i].excised.push_back(out[j].rect.intersect(out[i].rect));
      }
    }
  }
}

std::vector<Window> WindowManager::place(std::span<const WindowRequest> requests, int width, int height) const {
  std::vector<Window> out;
  place_into(requests, width, height, out);
  return out;
}

WindowMeasurement WindowManager::measure_one(const ImageView& image, const Window& window) const {
  WindowMeasurement m;
  m.ball_id = window.ball_id;
  const PixelRect inside = window.rect.intersect(PixelRect{0, 0, image.width, image.height});
  m.out_of_frame = inside.empty();
  if (m.out_of_frame) {
    m.verdict = WindowVerdict::kEmpty;
    m.moments.step = window.step;
    return m;
  }
  m.moments = window_moments(image, inside, window.step, options_.threshold, window.excised,
                             options_.support_threshold);
  m.verdict = judge(m.moments, options_.ballness, window.expected);
  const SubpixelCentroid c = subpixel_centroid(m.moments, options_.threshold, options_.centroid_noise);
  m.centroid_px = c.centre_px;
  m.extrapolated = c.extrapolated;
  m.covariance_px2 = Eigen::Matrix2d::Identity() * (c.sigma_px * c.sigma_px);
  if (options_.refocus) refocus(image, window, inside, m);
  return m;
}

void WindowManager::refocus(const ImageView& image, const Window& window, const PixelRect& inside,
                            WindowMeasurement& m) const {
  if (m.verdict != WindowVerdict::kValid && m.verdict != WindowVerdict::kNotABall) return;
  if (!(window.expected.radius_px > 0.0)) return;
  const double half = window.expected.radius_px + 0.5 * window.expected.blur_px + options_.refocus_margin_px;
  const double extent_px = 2.0 * (window.expected.radius_px + 0.5 * window.expected.blur_px) + 2.0;
  // A few passes at most: a glint pulls the first centroid, so the first
  // focus rectangle may still hold part of it, or cut the ball.
  Eigen::Vector2d c = m.centroid_px;
  bool recentred = false;
  for (int pass = 0; pass < 3; ++pass) {
    const PixelRect focus = PixelRect{static_cast<int>(std::floor(c.x() - half)), static_cast<int>(std::floor(c.y() - half)),
                                      static_cast<int>(std::ceil(c.x() + half)) + 1,
                                      static_cast<int>(std::ceil(c.y() + half)) + 1}
                                .intersect(inside);
    const PixelRect& b = m.moments.bright_bbox;
    const bool outside = b.x0 < focus.x0 || b.y0 < focus.y0 || b.x1 > focus.x1 || b.y1 > focus.y1;
    if (focus.empty()) return;
    const int step = step_for_budget(focus.width(), focus.height(), options_.pixel_budget);
    // A window read coarsely (its error bound outgrew the pixel budget)
    // found the ball; its centroid is off by up to about a step, and the
    // ball's own extent can be read at a finer one.
    const bool coarse = pass == 0 && step < window.step;
    // Bright pixels spread wider than one ball (its diameter and blur, and
    // a pixel of rim each side): something else lies beside it.
    const bool spread = b.width() > extent_px || b.height() > extent_px;
    if (!(outside || recentred || coarse || spread)) return;
    BlobMoments again = window_moments(image, focus, step, options_.threshold, window.excised,
                                       options_.support_threshold);
    if (step == 1 && again.bright_samples > 0) {
      // Something apart from the ball but inside its focus: excise it
      // (blob_isolation.h). The focus is read only when the window looked
      // suspect, so the labelling costs one more read of a ball's extent
      // then and nothing otherwise.
      const std::uint8_t level = options_.support_threshold > 0 && options_.support_threshold < options_.threshold
                                     ? options_.support_threshold
                                     : options_.threshold;
      std::vector<PixelRect> others = other_blobs(image, focus, level, window.excised);
      if (others.empty() && options_.bright_isolation && level < options_.threshold)
        others = other_blobs(image, focus, options_.threshold, window.excised, 0, 1 << 16,
                             options_.bright_isolation_min_peak, true);
      if (!others.empty()) {
        others.insert(others.end(), window.excised.begin(), window.excised.end());
        const long first_read = again.pixels_examined;
        again = window_moments(image, focus, step, options_.threshold, others, options_.support_threshold);
        again.pixels_examined += first_read + focus.area();  // the first read, and the labelling's
        m.isolated = true;
      }
    }
    const long read = m.moments.pixels_examined;
    const WindowVerdict verdict = judge(again, options_.ballness, window.expected);
    again.pixels_examined += read;
    m.moments.pixels_examined = again.pixels_examined;
    // The focus rectangle's own edge cuts nothing of one ball: a blob that
    // reaches it is the ball merged with something else, or the focus sits
    // off the ball because specks beside it pulled the first centroid (on
    // a coarse grid a speck hit by one sample weighs step^2 pixels; the
    // mocap render's specks 40 px from a thrown ball). Centre on what the
    // focus saw and look once more; a merged blob reaches the edge again,
    // and then the first measurement stays.
    if (again.touches_window_edge && !recentred && again.bright_samples > 0 && pass + 1 < 3) {
      c = Eigen::Vector2d(again.cx_px, again.cy_px);
      recentred = true;
      continue;
    }
    if (verdict != WindowVerdict::kValid || again.touches_window_edge) return;
    recentred = false;
    const SubpixelCentroid sc = subpixel_centroid(again, options_.threshold, options_.centroid_noise);
    m.moments = again;
    m.verdict = verdict;
    m.centroid_px = sc.centre_px;
    m.extrapolated = sc.extrapolated;
    m.covariance_px2 = Eigen::Matrix2d::Identity() * (sc.sigma_px * sc.sigma_px);
    m.refocused = true;
    c = m.centroid_px;
  }
}

void WindowManager::measure_into(const ImageView& image, std::span<const Window> windows,
                                 std::vector<WindowMeasurement>& out) const {
  out.resize(windows.size());
  for (std::size_t i = 0; i < windows.size(); ++i) out[i] = measure_one(image, windows[i]);
}

std::vector<WindowMeasurement> WindowManager::measure(const ImageView& image, std::span<const Window> windows) const {
  std::vector<WindowMeasurement> out;
  measure_into(image, windows, out);
  return out;
}

}  // namespace vigil
