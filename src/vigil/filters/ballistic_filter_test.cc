#include "vigil/filters/ballistic_filter.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

namespace vigil {
namespace {

// A camera 2.5 m from the origin along `dir` (horizontal), looking at it.
PinholeCamera looking_at_origin(const Eigen::Vector3d& position) {
  PinholeCamera c;
  c.name = "c";
  c.width_px = 1280;
  c.height_px = 1024;
  c.K << 1100, 0, 640, 0, 1100, 512, 0, 0, 1;
  c.D = {-0.1, 0.02, 0.0, 0.0, 0.0};
  const Eigen::Vector3d target(0, 0, 1.0);
  const Eigen::Vector3d z = (target - position).normalized();  // optical axis
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // image right
  const Eigen::Vector3d y = z.cross(x);                                      // image down
  c.R.row(0) = x.transpose();
  c.R.row(1) = y.transpose();
  c.R.row(2) = z.transpose();
  c.t = -c.R * position;
  return c;
}

TEST(BallisticFilter, FreeFlightIsExactWithoutDrag) {
  BallisticFilter f;
  const Eigen::Vector3d p0(0.1, -0.2, 1.0), v0(0.5, 0.3, 4.0);
  f.init(0.0, p0, Eigen::Matrix3d::Identity() * 1e-6, v0, 0.1);
  f.predict(0.37);
  const double t = 0.37;
  const Eigen::Vector3d g(0, 0, -9.81);
  EXPECT_LT((f.state().position() - (p0 + v0 * t + 0.5 * t * t * g)).norm(), 1e-12);
  EXPECT_LT((f.state().velocity() - (v0 + t * g)).norm(), 1e-12);
}

TEST(BallisticFilter, ZeroLengthPredictAndPeekChangeNothing) {
  BallisticFilter f;
  f.init(1.0, Eigen::Vector3d(0, 0, 1), Eigen::Matrix3d::Identity() * 1e-4,
         Eigen::Vector3d(1, 0, 2), 0.5);
  const BallisticState before = f.state();
  f.predict(1.0);
  f.predict(0.5);  // backwards: ignored
  const BallisticState peeked = f.peek(1.2);
  EXPECT_EQ(f.state().x, before.x);
  EXPECT_EQ(f.state().P, before.P);
  EXPECT_DOUBLE_EQ(peeked.t_s, 1.2);
  EXPECT_GT(peeked.P(2, 2), before.P(2, 2));  // uncertainty grows forward
}

TEST(BallisticFilter, DragSlowsTheBallAsTheOdeSays) {
  BallisticFilterOptions o;
  o.drag_per_m = 0.15;
  BallisticFilter f(o);
  const Eigen::Vector3d v0(6.0, 0.0, 3.0);
  f.init(0.0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1e-6, v0, 0.1);
  f.predict(0.5);
  // Reference: explicit Euler with a microsecond step (independent of RK4).
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = v0;
  const double h = 1e-6;
  for (int i = 0; i < 500000; ++i) {
    const Eigen::Vector3d a = o.gravity_m_s2 - o.drag_per_m * v.norm() * v;
    p += h * v;
    v += h * a;
  }
  EXPECT_LT((f.state().position() - p).norm(), 2e-5);
  EXPECT_LT((f.state().velocity() - v).norm(), 2e-5);
  EXPECT_LT(f.state().velocity().x(), 0.8 * v0.x());  // the drag did something
}

TEST(BallisticFilter, DragCovarianceFollowsTheLinearisedFlight) {
  // A small offset of the initial state must move the end state by F * offset,
  // with F the product the filter used; compare P's propagation with the
  // finite-difference transition.
  BallisticFilterOptions o;
  o.drag_per_m = 0.2;
  o.accel_sigma_m_s2 = 0.0;
  const Eigen::Vector3d p0(0, 0, 1), v0(3, 1, 5);
  const double dt = 0.1;
  kalman::Mat<6> F_fd;
  for (int j = 0; j < 6; ++j) {
    kalman::Vec<6> d = kalman::Vec<6>::Zero();
    d(j) = 1e-6;
    BallisticFilter a(o), b(o);
    a.init(0, p0 + d.head<3>(), Eigen::Matrix3d::Identity(), v0 + d.tail<3>(), 1);
    b.init(0, p0 - d.head<3>(), Eigen::Matrix3d::Identity(), v0 - d.tail<3>(), 1);
    a.predict(dt);
    b.predict(dt);
    F_fd.col(j) = (a.state().x - b.state().x) / 2e-6;
  }
  BallisticFilter f(o);
  f.init(0, p0, Eigen::Matrix3d::Identity() * 1e-4, v0, 1e-2);
  const kalman::Mat<6> P0 = f.state().P;
  f.predict(dt);
  const kalman::Mat<6> expected = F_fd * P0 * F_fd.transpose();
  EXPECT_LT((f.state().P - expected).norm() / expected.norm(), 1e-3);
}

TEST(BallisticFilter, ImpactWithAPaddleReversesTheApproachingVelocity) {
  BallisticFilterOptions o;
  o.restitution = 0.8;
  BallisticFilter f(o);
  f.init(0, Eigen::Vector3d(0, 0, 0.5), Eigen::Matrix3d::Identity() * 1e-6,
         Eigen::Vector3d(0.3, 0, -3.0), 0.05);
  f.apply_impact(StrikingBody{Eigen::Vector3d(0, 0, 0.45), Eigen::Vector3d(0, 0, 1.0)});
  // Relative normal velocity -4 becomes +3.2; paddle moves at +1.
  EXPECT_NEAR(f.state().velocity().z(), 1.0 + 3.2, 1e-12);
  EXPECT_NEAR(f.state().velocity().x(), 0.3, 1e-12);
  EXPECT_NEAR(std::sqrt(f.state().P(5, 5)), o.impact_velocity_sigma_m_s, 1e-12);
  // Without the body the mean stays, the velocity is uncertain again.
  f.apply_impact(std::nullopt);
  EXPECT_NEAR(f.state().velocity().z(), 4.2, 1e-12);
  EXPECT_NEAR(std::sqrt(f.state().P(5, 5)), o.unknown_impact_velocity_sigma_m_s, 1e-12);
}

TEST(BallisticFilter, PixelUpdatesFromTwoCamerasAreConsistent) {
  // Seeded throws seen at 60 Hz by two cameras with 0.3 px noise; the
  // normalised estimation error squared (NEES) of the 6-state must average
  // near 6 when the filter's covariance is honest.
  const PinholeCamera left = looking_at_origin({-1.0, -2.5, 1.2});
  const PinholeCamera right = looking_at_origin({1.0, -2.5, 1.2});
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.3);
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 0.09;
  BallisticFilterOptions o;
  // The truth is exactly ballistic, so the filter must assume (almost) no
  // process noise: any q it assumes that the truth lacks makes its
  // covariance larger than its errors and the NEES low.
  o.accel_sigma_m_s2 = 1e-3;
  double nees_sum = 0;
  int nees_n = 0;
  double final_error_m = 0;
  for (int run = 0; run < 200; ++run) {
    const Eigen::Vector3d p0(0.0, 0.0, 0.8);
    const Eigen::Vector3d v0(0.2 * (run % 5 - 2), 0.1, 4.0 + 0.01 * run);
    BallisticFilter f(o);
    f.init(0.0, p0 + Eigen::Vector3d(0.01, -0.01, 0.005), Eigen::Matrix3d::Identity() * 1e-4,
           Eigen::Vector3d(0, 0, 3.5), 2.0);
    for (int k = 1; k <= 40; ++k) {
      const double t = k / 60.0;
      const Eigen::Vector3d p = p0 + v0 * t + 0.5 * t * t * o.gravity_m_s2;
      const Eigen::Vector3d v = v0 + t * o.gravity_m_s2;
      f.predict(t);
      for (const PinholeCamera* cam : {&left, &right}) {
        const Eigen::Vector2d z = *cam->project(p) + Eigen::Vector2d(noise(rng), noise(rng));
        const auto in = f.pixel_innovation(*cam, z, R);
        ASSERT_TRUE(in.has_value());
        f.apply_pixel_update(*cam, R, *in);
      }
      if (k > 10) {
        kalman::Vec<6> e;
        e << f.state().position() - p, f.state().velocity() - v;
        nees_sum += e.dot(f.state().P.ldlt().solve(e));
        ++nees_n;
      }
      if (k == 40) final_error_m += (f.state().position() - p).norm() / 200.0;
    }
  }
  const double nees = nees_sum / nees_n;
  EXPECT_GT(nees, 4.5);
  EXPECT_LT(nees, 8.0);
  EXPECT_LT(final_error_m, 0.002);
}

}  // namespace
}  // namespace vigil
