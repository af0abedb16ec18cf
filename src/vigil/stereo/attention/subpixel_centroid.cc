#include "vigil/stereo/attention/subpixel_centroid.h"

#include <cmath>

namespace vigil {
namespace {

// A ball's support (the pixels it touches at all) is its thresholded blob
// plus a rim and the blur's dim ends: well under twice the area. More
// means something dim besides the ball (a glint's halo, a neighbour's
// blur) is in the support, and its centroid would pull.
constexpr double kMaxSupportOverBright = 2.0;

// The binary centroid's lean towards the lamp per grey level of threshold
// above the background: 0.32 px at 40 over 14 DN on `two` (more with blur).
constexpr double kBinaryLeanPxPerDn = 0.012;

}  // namespace

SubpixelCentroid subpixel_centroid(const BlobMoments& m, std::uint8_t threshold, const CentroidNoise& noise) {
  SubpixelCentroid out;
  out.centre_px = Eigen::Vector2d(m.cx_px, m.cy_px);
  const double sigma_t = centroid_sigma_px(m, noise);
  out.sigma_px = sigma_t;
  const double t_level = threshold - 0.5;
  const double s_level = m.support_threshold - 0.5;
  const bool usable = m.support_threshold > 0 && m.support_threshold < threshold && m.bright_samples > 0 &&
                      m.support_samples >= m.bright_samples && !m.support_touches &&
                      m.background_samples > 0 && std::isfinite(m.background_dn) && m.background_dn < s_level &&
                      m.support_m00_px <= kMaxSupportOverBright * m.m00_px;
  if (!usable) {
    // Asked for but not possible (the support blob cut by the window or the
    // image border, a dim neighbour in it): the binary centroid then carries
    // the lean the extrapolated centroids of the same track do not, a jump
    // of 0.3 px as a ball leaves the view, which becomes a velocity error
    // over the flight above it. Its size goes into the noise, so that these
    // fields weigh accordingly.
    if (m.support_threshold > 0 && m.support_threshold < threshold) {
      const double background = std::isfinite(m.background_dn) && m.background_samples > 0 && m.background_dn < t_level
                                    ? m.background_dn
                                    : static_cast<double>(m.support_threshold) - 0.5;
      const double lean = kBinaryLeanPxPerDn * (t_level - background);
      out.sigma_px = std::hypot(sigma_t, lean);
    }
    return out;
  }

  const double k = (s_level - m.background_dn) / (t_level - s_level);
  const Eigen::Vector2d c_s(m.support_cx_px, m.support_cy_px);
  out.centre_px = c_s + k * (c_s - out.centre_px);
  // The noise stays that of the binary centroid: the two masks share all
  // but a rim band, so their errors mostly cancel in c_s - c_t (measured on
  // the renders: the scatter is 1.1-1.2 times the binary centroid's, not
  // the sqrt((1 + k)^2 + k^2) = 1.7 times independent errors would give),
  // and CentroidNoise::sigma0_px is calibrated on this centroid.
  out.extrapolated = true;
  return out;
}

}  // namespace vigil
