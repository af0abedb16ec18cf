#include "vigil/stereo/attention/ballness.h"

#include <fmt/format.h>

#include <cmath>
#include <algorithm>
#include <limits>
#include <optional>
#include <numbers>

namespace vigil {

const char* to_string(WindowVerdict verdict) {
  switch (verdict) {
    case WindowVerdict::kValid: return "valid";
    case WindowVerdict::kEmpty: return "empty";
    case WindowVerdict::kNotABall: return "not_a_ball";
    case WindowVerdict::kTruncated: return "truncated";
  }
  return "unknown";
}

std::optional<WindowVerdict> window_verdict_from_string(std::string_view text) {
  for (WindowVerdict v : {WindowVerdict::kValid, WindowVerdict::kEmpty, WindowVerdict::kNotABall,
                          WindowVerdict::kTruncated}) {
    if (text == to_string(v)) return v;
  }
  return std::nullopt;
}

bool BallnessLimits::IsValid(std::string* error) const {
  auto fail = [&](const char* name, double value, const char* rule) {
    if (error) *error = fmt::format("ballness limit {} = {} is invalid: {}", name, value, rule);
    return false;
  };
  if (!(min_area_px >= 0)) return fail("min_area_px", min_area_px, "must be >= 0");
  if (!(min_area_ratio >= 0 && min_area_ratio < 1)) return fail("min_area_ratio", min_area_ratio, "must be in [0, 1)");
  if (!(empty_area_ratio >= 0 && empty_area_ratio <= min_area_ratio))
    return fail("empty_area_ratio", empty_area_ratio, "must be in [0, min_area_ratio]");
  if (!(max_area_ratio > 1)) return fail("max_area_ratio", max_area_ratio, "must be > 1");
  if (!(max_eigen_ratio >= 1)) return fail("max_eigen_ratio", max_eigen_ratio, "must be >= 1");
  if (!(ratio_slack_per_sample >= 0)) return fail("ratio_slack_per_sample", ratio_slack_per_sample, "must be >= 0");
  if (!(orientation_test_ratio >= 1)) return fail("orientation_test_ratio", orientation_test_ratio, "must be >= 1");
  if (!(max_orientation_error_rad > 0 && max_orientation_error_rad <= std::numbers::pi / 2))
    return fail("max_orientation_error_rad", max_orientation_error_rad, "must be in (0, pi/2]");
  if (!(min_compactness >= 0 && min_compactness <= 1)) return fail("min_compactness", min_compactness, "must be in [0, 1]");
  if (!(min_shape_samples >= 3)) return fail("min_shape_samples", static_cast<double>(min_shape_samples), "must be >= 3");
  return true;
}

double MomentShape::ratio() const {
  if (lambda_minor_px2 > 0) return lambda_major_px2 / lambda_minor_px2;
  return lambda_major_px2 > 0 ? std::numeric_limits<double>::infinity() : 1.0;
}

double MomentShape::compactness(double area_px) const {
  const double spread = 4.0 * std::numbers::pi * std::sqrt(lambda_major_px2 * lambda_minor_px2);
  return spread > 0 ? area_px / spread : 0.0;
}

MomentShape moment_shape(const BlobMoments& m) {
  // Eigenvalues of [[a, b], [b, c]]: (a + c)/2 +- sqrt(((a - c)/2)^2 + b^2);
  // the major axis is at atan2(2b, a - c) / 2.
  const double a = m.mu20_px2, b = m.mu11_px2, c = m.mu02_px2;
  const double mean = 0.5 * (a + c);
  const double radius = std::hypot(0.5 * (a - c), b);
  MomentShape s;
  s.lambda_major_px2 = mean + radius;
  s.lambda_minor_px2 = std::max(0.0, mean - radius);
  s.major_axis_rad = 0.5 * std::atan2(2.0 * b, a - c);
  return s;
}

WindowVerdict judge(const BlobMoments& m, const BallnessLimits& limits, const ExpectedBall& expected) {
  if (m.bright_samples == 0 || m.m00_px < limits.min_area_px) return WindowVerdict::kEmpty;
  // A cut blob has the moments of the part that was seen: its centroid is
  // pulled inwards. The window manager answers by growing the window, which
  // is right for every cause (the ball is off-centre because the prediction
  // is off, or sits on the image edge, or beside another window).
  if (m.touches_window_edge || m.touches_excised) return WindowVerdict::kTruncated;

  const double r = expected.radius_px;
  const double blur = std::max(0.0, expected.blur_px);
  if (r > 0) {
    const double disc = std::numbers::pi * r * r;
    if (m.m00_px < limits.empty_area_ratio * disc) return WindowVerdict::kEmpty;
    if (m.m00_px > limits.max_area_ratio * (disc + 2.0 * r * blur)) return WindowVerdict::kNotABall;
    // A smear can threshold shorter than its full length (its ends are
    // dimmer), so the lower bound is on the disc alone.
    if (m.m00_px < limits.min_area_ratio * disc) return WindowVerdict::kTruncated;
  }

  if (m.bright_samples < limits.min_shape_samples) return WindowVerdict::kValid;
  const MomentShape shape = moment_shape(m);
  const double ratio = shape.ratio();
  const double blur_ratio = r > 0 ? 1.0 + blur * blur / (3.0 * r * r) : 1.0;
  const double band = limits.max_eigen_ratio +
                      limits.ratio_slack_per_sample / std::sqrt(static_cast<double>(m.bright_samples));
  if (!(ratio <= band * blur_ratio)) return WindowVerdict::kNotABall;
  if (shape.compactness(m.m00_px) < limits.min_compactness) return WindowVerdict::kNotABall;
  const double dir_norm = expected.blur_direction.norm();
  if (ratio > limits.orientation_test_ratio && dir_norm > 0) {
    const double blur_axis = std::atan2(expected.blur_direction.y(), expected.blur_direction.x());
    // Axes, not directions: the angle between them is modulo pi.
    double d = std::remainder(shape.major_axis_rad - blur_axis, std::numbers::pi);
    if (std::abs(d) > limits.max_orientation_error_rad) return WindowVerdict::kNotABall;
  }
  return WindowVerdict::kValid;
}

Eigen::Vector2d known_blur_direction(const Eigen::Vector2d& image_velocity, const Eigen::Matrix2d& image_velocity_cov,
                                     double max_orientation_error_rad) {
  const double speed = image_velocity.norm();
  if (!(speed > 1e-9)) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d along = image_velocity / speed;
  const Eigen::Vector2d across(-along.y(), along.x());
  const double sigma_across = std::sqrt(std::max(0.0, across.dot(image_velocity_cov * across)));
  if (2.0 * sigma_across > speed * std::tan(max_orientation_error_rad)) return Eigen::Vector2d::Zero();
  return along;
}

WindowVerdict judge(const BlobMoments& moments, const BallnessLimits& limits, double expected_radius_px) {
  ExpectedBall e;
  e.radius_px = expected_radius_px;
  return judge(moments, limits, e);
}

double centroid_sigma_px(const BlobMoments& moments, const CentroidNoise& noise) {
  const double s = std::max(moments.step, 1);
  // An empty or one-sample blob has no size: take one sample's footprint.
  const double r = std::max(std::sqrt(moments.m00_px / std::numbers::pi), 0.5 * s);
  const double q = noise.quantisation_gain * noise.quantisation_gain * s * s * s / (12.0 * std::numbers::pi * r);
  return std::sqrt(noise.sigma0_px * noise.sigma0_px + q);
}

std::optional<EdgeCutBall> edge_cut_ball(const BlobMoments& m, const ExpectedBall& expected,
                                         const PixelRect& window, const PixelRect& frame,
                                         const BallnessLimits& limits, const EdgeCutLimits& cut,
                                         const CentroidNoise& noise) {
  const double r = expected.radius_px;
  if (!(r > 0.0) || m.m00_px < limits.min_area_px || m.touches_excised) return std::nullopt;
  const PixelRect& b = m.bright_bbox;
  if (b.empty()) return std::nullopt;
  // Which borders the blob touches; exactly one (a corner cut leaves two
  // unknowns and a thin wedge).
  const bool left = b.x0 <= frame.x0, right = b.x1 >= frame.x1, top = b.y0 <= frame.y0, bottom = b.y1 >= frame.y1;
  if (left + right + top + bottom != 1) return std::nullopt;
  // The other sides must be dark: a blob reaching them may be cut by the
  // window as well. (The window side lying on the border is the border.)
  const int s = std::max(1, m.step);
  if (!left && b.x0 < window.x0 + s) return std::nullopt;
  if (!right && b.x1 > window.x1 - s) return std::nullopt;
  if (!top && b.y0 < window.y0 + s) return std::nullopt;
  if (!bottom && b.y1 > window.y1 - s) return std::nullopt;

  const Eigen::Vector2d d = expected.blur_direction.norm() > 0 ? Eigen::Vector2d(expected.blur_direction.normalized())
                                                                : Eigen::Vector2d::Zero();
  const double L = std::max(0.0, expected.blur_px);
  const bool across_x = left || right;            // the border is a column: x is cut
  const int a = across_x ? 0 : 1;                 // cut axis
  const double blur_across = 0.5 * L * (d.norm() > 0 ? std::abs(d[a]) : 1.0);
  const double blur_along = 0.5 * L * (d.norm() > 0 ? std::abs(d[1 - a]) : 1.0);
  // Far edge: the centre of the last bright sample furthest from the border
  // (samples are s pixels apart; the blob's bbox covers [x, x + s)).
  const bool low_border = left || top;
  const double far = low_border ? (across_x ? b.x1 : b.y1) - 0.5 * (s + 1) : (across_x ? b.x0 : b.y0) + 0.5 * (s - 1);
  const double rim = r + blur_across - cut.rim_inset_px - 0.5 * (s - 1);
  const double centre_across = low_border ? far - rim : far + rim;
  // Extents: no more than the ball (with blur) along the border, and across.
  const double along_extent = across_x ? b.height() : b.width();
  const double across_extent = across_x ? b.width() : b.height();
  if (along_extent > 2.0 * (r + blur_along) + 2.0 * s || across_extent > 2.0 * (r + blur_across) + s)
    return std::nullopt;
  // Signed distance of the centre from the border line (pixel centres at
  // integer coordinates: the border lies half a pixel outside the first
  // pixel), positive inside the image.
  const double border = low_border ? (across_x ? frame.x0 : frame.y0) - 0.5 : (across_x ? frame.x1 : frame.y1) - 0.5;
  const double h = low_border ? centre_across - border : border - centre_across;
  const double re = r + blur_across;  // the smear extends the disc across the border
  if (h >= re) return std::nullopt;   // the ball would be whole: not a cut
  const double hc = std::clamp(h / re, -1.0, 1.0);
  const double visible = (std::acos(-hc) + hc * std::sqrt(1.0 - hc * hc)) / std::numbers::pi;
  if (visible < cut.min_visible_fraction) return std::nullopt;
  const double full_area = std::numbers::pi * r * r + 2.0 * r * L;  // disc swept along the blur
  const double ratio = m.m00_px / (visible * full_area);
  if (ratio < limits.min_area_ratio || ratio > limits.max_area_ratio) return std::nullopt;

  EdgeCutBall out;
  out.visible_fraction = visible;
  out.centre_px[a] = centre_across;
  out.centre_px[1 - a] = across_x ? m.cy_px : m.cx_px;
  const double sc = centroid_sigma_px(m, noise);
  const double quant = static_cast<double>(s) / std::sqrt(12.0);
  const double sr = cut.radius_sigma_fraction * r;
  out.covariance_px2.setZero();
  out.covariance_px2(a, a) = sc * sc + quant * quant + sr * sr;
  // Along the border the segment's centroid is whole-ball quality on fewer
  // pixels: inflate by the missing share.
  out.covariance_px2(1 - a, 1 - a) = sc * sc / visible;
  return out;
}

}  // namespace vigil
