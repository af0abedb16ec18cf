#include "vigil/stereo/cameras/camera_rig.h"

#include <Eigen/Dense>
#include <cmath>

namespace vigil {
namespace {

// A triangulated point nearer than this to any camera's image plane is
// treated as behind it: no lens focuses closer than a millimetre, and the
// projection's Jacobian grows as 1/depth, so Gauss-Newton would be steered by
// a meaningless pixel.
constexpr double kMinDepthM = 1e-3;

// Rays closer to parallel than this carry no range information worth having
// (1 mm of baseline per metre of range): the normal equations become so
// ill-conditioned that the point slides along the rays with the noise.
constexpr double kMinRayAngleRad = 1e-3;

// Gauss-Newton from the linear solution converges quadratically; a handful
// of steps reach machine precision for any lens a calibration produces.
constexpr int kMaxIterations = 10;
// Stop when a step moves the point less than this (a nanometre).
constexpr double kStepToleranceM = 1e-9;

bool usable(const PixelObservation& o, int cameras) {
  return o.camera >= 0 && o.camera < cameras && std::isfinite(o.pixel.x()) && std::isfinite(o.pixel.y()) &&
         std::isfinite(o.sigma_px) && o.sigma_px > 0.0;
}

// Weighted reprojection cost sum |(pixel(x) - observed) / sigma|^2 with its
// Gauss-Newton normal equations H = J^T W J and g = J^T W r; nothing when x
// lies behind any observing camera.
struct Normal {
  double cost = 0.0;
  double sum_sq_px = 0.0;  // unweighted, for the rms
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g = Eigen::Vector3d::Zero();
};

std::optional<Normal> evaluate(const CameraRig& rig, std::span<const PixelObservation> obs,
                               const Eigen::Vector3d& x) {
  Normal n;
  for (const PixelObservation& o : obs) {
    const PinholeCamera& cam = rig.camera(o.camera);
    const Eigen::Vector3d c = cam.to_camera(x);
    if (!(c.z() >= kMinDepthM)) return std::nullopt;
    const Eigen::Vector2d r_px = cam.distort({c.x() / c.z(), c.y() / c.z()}) - o.pixel;
    const double w = 1.0 / (o.sigma_px * o.sigma_px);
    n.cost += w * r_px.squaredNorm();
    n.sum_sq_px += r_px.squaredNorm();
    const Eigen::Matrix<double, 2, 3> J = cam.projection_jacobian(x);
    n.H += w * J.transpose() * J;
    n.g += w * J.transpose() * r_px;
  }
  return n;
}

}  // namespace

int CameraRig::index_of(std::string_view name) const {
  for (int i = 0; i < size(); ++i) {
    if (cameras_[i].name == name) return i;
  }
  return -1;
}

std::vector<std::optional<Eigen::Vector2d>> CameraRig::project(const Eigen::Vector3d& p_world) const {
  std::vector<std::optional<Eigen::Vector2d>> out;
  out.reserve(cameras_.size());
  for (const PinholeCamera& cam : cameras_) out.push_back(cam.project(p_world));
  return out;
}

std::optional<Triangulation> CameraRig::triangulate(std::span<const PixelObservation> observations) const {
  // An observation naming no camera of this rig, or with a meaningless pixel
  // or sigma, is a caller's bug; answering without it would hide that.
  for (const PixelObservation& o : observations) {
    if (!usable(o, size())) return std::nullopt;
  }
  // Distinct cameras, counted without allocating (a handful of observations).
  int distinct = 0;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i && !seen; ++j) seen = observations[j].camera == observations[i].camera;
    distinct += !seen;
  }
  if (distinct < 2) return std::nullopt;

  // 1. Linear: the point x minimising sum_i w_i |(I - d_i d_i^T)(x - o_i)|^2,
  //    the squared distances to the rays (o_i, d_i). Its normal equations
  //    A x = b are the paper's pseudo-inverse. w_i = (f_i / sigma_i)^2 is the
  //    inverse angular variance of ray i; the range is unknown here, so near
  //    and far cameras are not told apart until step 2.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero(), M = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const PixelObservation& o : observations) {
    const PinholeCamera& cam = camera(o.camera);
    const Ray ray = cam.back_project(o.pixel);
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - ray.direction * ray.direction.transpose();
    const double w = cam.focal_px() * cam.focal_px() / (o.sigma_px * o.sigma_px);
    A += w * P;
    b += w * P * ray.origin;
    M += P;
  }
  // The unweighted M = sum (I - d d^T) has, for two rays at angle theta, the
  // smallest eigenvalue 1 - cos(theta); scaling by 2/n keeps roughly that
  // meaning for n rays (a typical pairwise angle). Parallel rays leave it
  // near zero.
  const double lambda_min = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M, Eigen::EigenvaluesOnly).eigenvalues()(0);
  const double n_rays = static_cast<double>(observations.size());
  if (2.0 * lambda_min / n_rays < 1.0 - std::cos(kMinRayAngleRad)) return std::nullopt;
  Eigen::Vector3d x = A.ldlt().solve(b);
  if (!x.allFinite()) return std::nullopt;

  // 2. Gauss-Newton on the weighted reprojection error, which is the maximum
  //    likelihood point for Gaussian centroid noise (the ray distances of
  //    step 1 weight far cameras too strongly). A step that raises the cost
  //    or crosses behind a camera is halved.
  auto at = evaluate(*this, observations, x);
  if (!at) return std::nullopt;  // the rays meet behind a camera
  for (int it = 0; it < kMaxIterations; ++it) {
    const Eigen::Vector3d dx = -at->H.ldlt().solve(at->g);
    if (!dx.allFinite()) return std::nullopt;
    double alpha = 1.0;
    std::optional<Normal> next;
    for (int halving = 0; halving < 20; ++halving, alpha *= 0.5) {
      next = evaluate(*this, observations, x + alpha * dx);
      if (next && next->cost <= at->cost) break;
      next.reset();
    }
    if (!next) break;  // no descent left: at the minimum to rounding
    x += alpha * dx;
    at = next;
    if (alpha * dx.norm() < kStepToleranceM) break;
  }

  // 3. First-order covariance at the solution: (J^T W J)^-1. H is positive
  //    definite whenever the rays cross at an angle, which step 1 checked;
  //    guard anyway so a pathological lens cannot hand out a NaN covariance.
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(at->H);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || (ldlt.vectorD().array() <= 0.0).any()) {
    return std::nullopt;
  }
  Triangulation t;
  t.position_m = x;
  const Eigen::Matrix3d P = ldlt.solve(Eigen::Matrix3d::Identity());
  t.covariance_m2 = 0.5 * (P + P.transpose());  // exactly symmetric for the filters
  if (!t.covariance_m2.allFinite()) return std::nullopt;
  // Root mean square of the per-observation reprojection distance, in pixels.
  t.rms_reprojection_px = std::sqrt(at->sum_sq_px / n_rays);
  t.cameras = distinct;
  return t;
}

}  // namespace vigil
