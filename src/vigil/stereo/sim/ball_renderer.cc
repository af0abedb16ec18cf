#include "vigil/stereo/sim/ball_renderer.h"

#include "vigil/core/sim_random.h"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace vigil::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Standard normal quantiles at the centres of 65536 equal-probability bins:
// a 16-bit uniform number indexes a Gaussian deviate, four per 64-bit draw,
// which is what makes whole-frame noise cost about a millisecond. Found by
// Newton's method on Phi(z) = erfc(-z / sqrt 2) / 2 (monotone from z = 0
// because Phi is convex below 0), mirrored, and rescaled to unit variance
// (the bins truncate the tails at 4.3 sigma, a 0.03 % loss).
std::vector<float> normal_quantiles() {
  constexpr int n = 65536;
  std::vector<double> z(n);
  for (int i = 0; i < n / 2; ++i) {
    const double p = (i + 0.5) / n;
    double x = 0.0;
    for (int it = 0; it < 100; ++it) {
      const double f = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
      const double step = f / (std::exp(-0.5 * x * x) / std::sqrt(2.0 * kPi));
      x -= step;
      if (std::abs(step) < 1e-13) break;
    }
    z[i] = x;
    z[n - 1 - i] = -x;
  }
  double var = 0.0;
  for (double v : z) var += v * v;
  const double scale = 1.0 / std::sqrt(var / n);
  std::vector<float> out(n);
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>(z[i] * scale);
  return out;
}

// 16-bit uniform indices, four per SplitMix64 draw.
class NoiseIndex {
 public:
  explicit NoiseIndex(std::uint64_t seed) : rng_(seed) {}
  unsigned next() {
    if (left_ == 0) {
      bits_ = rng_.next();
      left_ = 4;
    }
    const unsigned i = static_cast<unsigned>(bits_ & 0xFFFFu);
    bits_ >>= 16;
    --left_;
    return i;
  }

 private:
  SplitMix64 rng_;
  std::uint64_t bits_ = 0;
  int left_ = 0;
};

// Four sub-pixel offsets of a rotated grid: their mean is exactly zero (no
// centroid bias) and each row and column of a 4 x 4 grid holds one, the best
// edge anti-aliasing four samples give.
constexpr std::array<std::array<double, 2>, 4> kSubPixel{{{-0.375, -0.125}, {0.125, -0.375}, {0.375, 0.125}, {-0.125, 0.375}}};

struct Rect {
  int x0, y0, x1, y1;  // half-open
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  bool contains(int x, int y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

// Bounds of real pixel coordinates as a pixel rectangle, grown by margin and
// clipped to the image; pixel x covers [x - 0.5, x + 0.5].
Rect to_rect(double u0, double v0, double u1, double v1, double margin, int w, int h) {
  Rect r{static_cast<int>(std::floor(u0 - margin + 0.5)), static_cast<int>(std::floor(v0 - margin + 0.5)),
         static_cast<int>(std::floor(u1 + margin + 0.5)) + 1, static_cast<int>(std::floor(v1 + margin + 0.5)) + 1};
  r.x0 = std::clamp(r.x0, 0, w);
  r.x1 = std::clamp(r.x1, 0, w);
  r.y0 = std::clamp(r.y0, 0, h);
  r.y1 = std::clamp(r.y1, 0, h);
  return r;
}

// A ball at one sub-exposure, in the camera frame.
struct SphereSample {
  bool valid = false;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  double cc = 0.0;  // |c|^2 - r^2
};

// Pixel bounds of a sphere's image: the silhouette cone touches the sphere
// on a circle of radius r |c| / sqrt(|c|^2 - r^2) in the plane through c
// normal to the line of sight; eight points on it (grown by `grow`),
// projected with distortion, bound the image.
bool sphere_bounds(const PinholeCamera& cam, const Eigen::Vector3d& c, double r, double grow, Eigen::Vector4d& box) {
  const double d2 = c.squaredNorm();
  if (c.z() < 1.5 * r || d2 <= r * r) return false;
  const double rs = grow * r * std::sqrt(d2) / std::sqrt(d2 - r * r);
  const Eigen::Vector3d e1 = c.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d e2 = c.cross(e1).normalized();
  box << 1e300, 1e300, -1e300, -1e300;
  for (int i = 0; i < 8; ++i) {
    const double a = i * kPi / 4.0;
    const Eigen::Vector3d p = c + rs * (std::cos(a) * e1 + std::sin(a) * e2);
    if (p.z() <= 0.0) return false;
    const Eigen::Vector2d px = cam.distort({p.x() / p.z(), p.y() / p.z()});
    box[0] = std::min(box[0], px.x());
    box[1] = std::min(box[1], px.y());
    box[2] = std::max(box[2], px.x());
    box[3] = std::max(box[3], px.y());
  }
  return true;
}

}  // namespace

Eigen::Vector2d ImageSpot::at(double t) const {
  const double a = omega_rad_s * t + phase_rad;
  return centre_px + Eigen::Vector2d(orbit_px.x() * std::cos(a), orbit_px.y() * std::sin(a));
}

BallRenderer::BallRenderer(CameraRig rig, RenderOptions o, std::uint64_t seed)
    : rig_(std::move(rig)), options_(o), seed_(seed) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("BallRenderer: " + what); };
  if (rig_.size() == 0) bad("the rig has no cameras");
  if (!(o.background_dn >= 0.0 && o.ball_dn <= 255.0 && o.ball_dn > o.background_dn))
    bad(fmt::format("need 0 <= background ({}) < ball ({}) <= 255 DN", o.background_dn, o.ball_dn));
  if (!(o.ambient >= 0.0 && o.ambient <= 1.0)) bad(fmt::format("ambient {} is outside [0, 1]", o.ambient));
  if (!(o.light_W.norm() > 0.0)) bad("the light direction is zero");
  if (!(o.noise_sigma_dn >= 0.0 && o.noise_sigma_dn < 64.0)) bad(fmt::format("noise {} DN is outside [0, 64)", o.noise_sigma_dn));
  if (o.min_samples < 1 || o.max_samples < o.min_samples || o.max_samples > 1024)
    bad(fmt::format("samples {}..{} per pixel: need 1 <= min <= max <= 1024", o.min_samples, o.max_samples));
  if (!(o.blur_step_px > 0.0)) bad(fmt::format("blur step {} px is not positive", o.blur_step_px));
  if (o.static_spots < 0 || o.static_spots > 100) bad(fmt::format("{} static spots: need 0 to 100", o.static_spots));
  if (!(o.spot_sigma_px > 0.0)) bad(fmt::format("spot sigma {} px is not positive", o.spot_sigma_px));
  options_.light_W.normalize();

  normal_quantiles_ = normal_quantiles();
  background_lut_.resize(normal_quantiles_.size());
  for (std::size_t i = 0; i < normal_quantiles_.size(); ++i)
    background_lut_[i] = static_cast<std::uint8_t>(
        std::clamp(std::lround(o.background_dn + o.noise_sigma_dn * normal_quantiles_[i]), 0L, 255L));

  for (int c = 0; c < rig_.size(); ++c) {
    const PinholeCamera& cam = rig_.camera(c);
    CameraData d;
    SplitMix64 rng(mix_seed(seed_, 0x5B07 + c));
    const double w = cam.width_px, h = cam.height_px, s = w / 1280.0;
    for (int i = 0; i < o.static_spots; ++i) {
      ImageSpot spot;
      spot.centre_px = {rng.uniform(8.0, w - 8.0), rng.uniform(8.0, h - 8.0)};
      spot.sigma_px = o.spot_sigma_px * rng.uniform(0.8, 1.3);
      spot.peak_dn = o.spot_peak_dn * rng.uniform(0.7, 1.0);
      d.spots.push_back(spot);
    }
    if (o.moving_spot) {
      // Low in the image, where the robot arm works.
      ImageSpot spot;
      spot.centre_px = {rng.uniform(0.25 * w, 0.75 * w), rng.uniform(0.62 * h, 0.85 * h)};
      spot.orbit_px = {rng.uniform(40.0, 90.0) * s, rng.uniform(15.0, 40.0) * s};
      spot.omega_rad_s = 2.0 * kPi * rng.uniform(0.3, 0.6);
      spot.phase_rad = rng.uniform(0.0, 2.0 * kPi);
      spot.sigma_px = o.spot_sigma_px * 1.3;
      spot.peak_dn = o.spot_peak_dn;
      d.spots.push_back(spot);
    }
    d.corner_xy.assign(static_cast<std::size_t>(cam.width_px + 1) * (cam.height_px + 1) * 2, 0.0f);
    d.corner_row_done.assign(cam.height_px + 1, 0);
    d.stamp.assign(static_cast<std::size_t>(cam.width_px) * cam.height_px, 0u);
    cameras_.push_back(std::move(d));
  }
}

void BallRenderer::ensure_corner_rows(int camera, int y0, int y1) {
  const PinholeCamera& cam = rig_.camera(camera);
  CameraData& d = cameras_[camera];
  const int stride = cam.width_px + 1;
  for (int j = std::max(0, y0); j <= std::min(y1, cam.height_px); ++j) {
    if (d.corner_row_done[j]) continue;
    for (int i = 0; i <= cam.width_px; ++i) {
      const Eigen::Vector2d n = cam.undistort({i - 0.5, j - 0.5});
      d.corner_xy[2 * (static_cast<std::size_t>(j) * stride + i)] = static_cast<float>(n.x());
      d.corner_xy[2 * (static_cast<std::size_t>(j) * stride + i) + 1] = static_cast<float>(n.y());
    }
    d.corner_row_done[j] = 1;
  }
}

RenderStats BallRenderer::render(const JuggleScenario& scene, int camera, std::int64_t frame, double t0,
                                 double exposure, cv::Mat& image) {
  if (camera < 0 || camera >= rig_.size())
    throw std::out_of_range(fmt::format("BallRenderer::render: camera {} of {}", camera, rig_.size()));
  if (!(exposure >= 0.0)) throw std::invalid_argument(fmt::format("BallRenderer::render: exposure {} s is negative", exposure));
  const PinholeCamera& cam = rig_.camera(camera);
  const RenderOptions& o = options_;
  const int w = cam.width_px, h = cam.height_px;
  image.create(h, w, CV_8UC1);
  RenderStats stats;

  // 1. Background and its noise, everywhere.
  NoiseIndex noise(mix_seed(mix_seed(seed_, 0xF00D + camera), static_cast<std::uint64_t>(frame)));
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = image.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) row[x] = background_lut_[noise.next()];
  }

  // 2. How many sub-exposures: enough that a ball moves at most
  // blur_step_px between two, a multiple of the four sub-pixel offsets.
  const int nb = scene.balls();
  const double r = scene.ball_radius_m();
  double motion_px = 0.0;
  for (int b = 0; b < nb; ++b) {
    Eigen::Vector2d prev = Eigen::Vector2d::Zero();
    bool have_prev = false;
    for (int i = 0; i <= 4; ++i) {
      const BallState s = scene.state(b, t0 + exposure * i / 4.0);
      const auto px = s.present ? cam.project(s.p_WB) : std::nullopt;
      if (px && have_prev) motion_px += (*px - prev).norm();
      have_prev = px.has_value();
      if (px) prev = *px;
    }
  }
  int n = static_cast<int>(std::ceil(motion_px / o.blur_step_px)) + 1;
  n = std::clamp(n, o.min_samples, o.max_samples);
  n = 4 * ((n + 3) / 4);
  stats.samples = n;
  std::vector<double> t_k(n);
  for (int k = 0; k < n; ++k) t_k[k] = t0 + exposure * (k + 0.5) / n;

  // 3. Every ball at every sub-exposure, and the pixels it may touch.
  std::vector<SphereSample> spheres(static_cast<std::size_t>(nb) * n);
  std::vector<Rect> ball_rect(nb, Rect{0, 0, 0, 0});
  std::vector<Rect> rects;
  for (int b = 0; b < nb; ++b) {
    Eigen::Vector4d bounds(1e300, 1e300, -1e300, -1e300);
    bool any = false;
    for (int k = 0; k < n; ++k) {
      const BallState s = scene.state(b, t_k[k]);
      if (!s.present) continue;
      SphereSample& sp = spheres[static_cast<std::size_t>(b) * n + k];
      sp.c = cam.to_camera(s.p_WB);
      Eigen::Vector4d box;
      if (!sphere_bounds(cam, sp.c, r, 1.05, box)) continue;
      sp.valid = true;
      sp.cc = sp.c.squaredNorm() - r * r;
      bounds.head<2>() = bounds.head<2>().cwiseMin(box.head<2>());
      bounds.tail<2>() = bounds.tail<2>().cwiseMax(box.tail<2>());
      any = true;
    }
    if (!any) continue;
    ball_rect[b] = to_rect(bounds[0], bounds[1], bounds[2], bounds[3], 1.5, w, h);
    if (!ball_rect[b].empty()) rects.push_back(ball_rect[b]);
  }
  const std::vector<ImageSpot>& spots = cameras_[camera].spots;
  std::vector<Rect> spot_rect(spots.size(), Rect{0, 0, 0, 0});
  for (std::size_t i = 0; i < spots.size(); ++i) {
    const Eigen::Vector2d a = spots[i].at(t0), b = spots[i].at(t0 + exposure), m = spots[i].at(t0 + 0.5 * exposure);
    const Eigen::Vector2d lo = a.cwiseMin(b).cwiseMin(m), hi = a.cwiseMax(b).cwiseMax(m);
    spot_rect[i] = to_rect(lo.x(), lo.y(), hi.x(), hi.y(), 4.0 * spots[i].sigma_px + 1.0, w, h);
    if (!spot_rect[i].empty()) rects.push_back(spot_rect[i]);
  }
  stats.rects = static_cast<int>(rects.size());
  // Rectangles may overlap (two balls, a ball and a glint): each pixel is
  // cast once, with every object whose rectangle holds it, and stamped so
  // that the next rectangle skips it. (Merging overlapping rectangles into
  // their union would cast the empty corners of a five-ball cascade too.)
  CameraData& cd = cameras_[camera];
  if (++cd.stamp_now == 0) {  // wrapped after 4e9 renders: start afresh
    std::fill(cd.stamp.begin(), cd.stamp.end(), 0u);
    cd.stamp_now = 1;
  }

  // 4. Cast the rays of those pixels.
  const Eigen::Vector3d light_C = cam.R * o.light_W;
  const double lit = o.ball_dn - o.background_dn;
  const int stride = w + 1;
  std::vector<int> balls_here;
  std::vector<std::size_t> spots_here;
  std::vector<Eigen::Vector2d> spot_at(spots.size() * n);
  for (std::size_t i = 0; i < spots.size(); ++i)
    for (int k = 0; k < n; ++k) spot_at[i * n + k] = spots[i].at(t_k[k]);
  for (const Rect& rc : rects) {
    ensure_corner_rows(camera, rc.y0, rc.y1);
    const std::vector<float>& g = cd.corner_xy;
    for (int y = rc.y0; y < rc.y1; ++y) {
      std::uint8_t* row = image.ptr<std::uint8_t>(y);
      std::uint32_t* stamp = cd.stamp.data() + static_cast<std::size_t>(y) * w;
      for (int x = rc.x0; x < rc.x1; ++x) {
        if (stamp[x] == cd.stamp_now) continue;
        stamp[x] = cd.stamp_now;
        ++stats.pixels_cast;
        balls_here.clear();
        spots_here.clear();
        for (int b = 0; b < nb; ++b)
          if (ball_rect[b].contains(x, y)) balls_here.push_back(b);
        for (std::size_t i = 0; i < spots.size(); ++i)
          if (spot_rect[i].contains(x, y)) spots_here.push_back(i);
        // The ray direction over the pixel, bilinear in its four corners.
        const std::size_t i00 = 2 * (static_cast<std::size_t>(y) * stride + x), i10 = i00 + 2;
        const std::size_t i01 = i00 + 2 * stride, i11 = i01 + 2;
        const double cx = 0.25 * (g[i00] + g[i10] + g[i01] + g[i11]);
        const double cy = 0.25 * (g[i00 + 1] + g[i10 + 1] + g[i01 + 1] + g[i11 + 1]);
        const double ux = 0.5 * (g[i10] + g[i11] - g[i00] - g[i01]), uy = 0.5 * (g[i10 + 1] + g[i11 + 1] - g[i00 + 1] - g[i01 + 1]);
        const double vx = 0.5 * (g[i01] + g[i11] - g[i00] - g[i10]), vy = 0.5 * (g[i01 + 1] + g[i11 + 1] - g[i00 + 1] - g[i10 + 1]);
        double acc = 0.0;
        // Each pixel starts the offset cycle at its own phase. With one
        // phase for all, the offset drifted with time inside every group of
        // four sub-exposures, so a moving ball was sampled ahead on one side
        // and behind on the other: its centroid leaned along the motion (up
        // to 0.2 px, flipping at each apex). With phase x + 2y every row and
        // column holds phases p and p + 2 (two pixels apart along a row,
        // adjacent along a column), whose offsets are opposite, so the
        // drift cancels along any edge; the image stays deterministic.
        const int phase = x + 2 * y;
        for (int k = 0; k < n; ++k) {
          const std::array<double, 2>& offset = kSubPixel[static_cast<std::size_t>((k + phase) & 3)];
          const double du = offset[0], dv = offset[1];
          const double dx = cx + du * ux + dv * vx, dy = cy + du * uy + dv * vy;  // ray (dx, dy, 1)
          const double a = dx * dx + dy * dy + 1.0;
          double best = 1e300;
          const SphereSample* hit = nullptr;
          for (int b : balls_here) {
            const SphereSample& sp = spheres[static_cast<std::size_t>(b) * n + k];
            if (!sp.valid) continue;
            // |s d - c|^2 = r^2: the nearer root s = (d.c - sqrt(disc)) / |d|^2.
            const double bc = dx * sp.c.x() + dy * sp.c.y() + sp.c.z();
            const double disc = bc * bc - a * sp.cc;
            if (disc < 0.0 || bc <= 0.0) continue;
            const double s = (bc - std::sqrt(disc)) / a;
            if (s < best) {
              best = s;
              hit = &sp;
            }
          }
          if (hit) {
            const Eigen::Vector3d normal = (Eigen::Vector3d(best * dx, best * dy, best) - hit->c) / r;
            acc += lit * (o.ambient + (1.0 - o.ambient) * std::max(0.0, normal.dot(light_C)));
          } else {
            for (std::size_t i : spots_here) {
              const ImageSpot& sp = spots[i];
              const Eigen::Vector2d d = Eigen::Vector2d(x + du, y + dv) - spot_at[i * n + k];
              acc += sp.peak_dn * std::exp(-0.5 * d.squaredNorm() / (sp.sigma_px * sp.sigma_px));
            }
          }
        }
        const double value = o.background_dn + acc / n + o.noise_sigma_dn * normal_quantiles_[noise.next()];
        row[x] = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
  }
  stats.pixels_cast *= n;
  return stats;
}

std::vector<BallProjection> BallRenderer::project(const JuggleScenario& scene, int camera, double t) const {
  const PinholeCamera& cam = rig_.camera(camera);
  const double r = scene.ball_radius_m();
  std::vector<BallProjection> out(scene.balls());
  for (int b = 0; b < scene.balls(); ++b) {
    BallProjection& p = out[b];
    p.ball = b;
    const BallState s = scene.state(b, t);
    p.present = s.present;
    if (!s.present) continue;
    const Eigen::Vector3d c = cam.to_camera(s.p_WB);
    p.depth_m = c.norm();
    p.in_front = c.z() > r;
    if (!p.in_front) continue;
    p.pixel = *cam.project(s.p_WB);
    Eigen::Vector4d box;
    if (sphere_bounds(cam, c, r, 1.0, box)) p.radius_px = 0.25 * ((box[2] - box[0]) + (box[3] - box[1]));
    p.in_view = cam.in_image(p.pixel);
  }
  for (BallProjection& p : out) {
    if (!p.in_front) continue;
    for (const BallProjection& q : out) {
      if (q.ball == p.ball || !q.in_front) continue;
      const double gap = (p.pixel - q.pixel).norm() - p.radius_px - q.radius_px;
      if (gap < 1.0) p.merged = true;
      if (gap < 0.0 && q.depth_m < p.depth_m) p.occluded = true;
    }
  }
  return out;
}

}  // namespace vigil::sim
