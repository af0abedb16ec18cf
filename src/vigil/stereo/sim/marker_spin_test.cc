// The ball's centre must come out of a spinning ball's marker path, and a
// ball that does not spin (or a flight too short to show it) must not be
// given a circle the data cannot support.
#include "vigil/stereo/sim/marker_spin.h"
#include "vigil/core/units.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <stdexcept>

namespace vigil::sim {
namespace {

struct Flight {
  std::vector<double> t;
  std::vector<Eigen::Vector3d> marker, centre;
};

// A ball thrown from (0.1, 0.2, 0.9) at (0.3, -0.2, 3.5) m/s, spinning at
// w about a tilted axis, its marker r from the centre at 30 degrees
// latitude (so it circles at r cos 30 and sits r sin 30 along the axis),
// sampled at 300 Hz with white noise.
Flight spinning_flight(double duration_s, double w, double r, double noise_m, unsigned seed) {
  Flight f;
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, noise_m);
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.4).normalized();
  const Eigen::Vector3d m0 = axis.unitOrthogonal() * r * std::cos(M_PI / 6) + axis * r * std::sin(M_PI / 6);
  for (double t = 0.0; t <= duration_s; t += 1.0 / 300.0) {
    const Eigen::Vector3d c(0.1 + 0.3 * t, 0.2 - 0.2 * t, 0.9 + 3.5 * t - 0.5 * kGravity_m_s2 * t * t);
    const Eigen::Vector3d m = c + Eigen::AngleAxisd(w * t, axis) * m0 + Eigen::Vector3d(n(rng), n(rng), n(rng));
    f.t.push_back(t);
    f.centre.push_back(c);
    f.marker.push_back(m);
  }
  return f;
}

TEST(MarkerSpin, RecoversTheCentreOfASpinningBallUpToItsAxialOffset) {
  const double r = 0.03, noise = 2e-4;
  const Flight f = spinning_flight(0.7, 7.0, r, noise, 1);
  const int last = static_cast<int>(f.t.size()) - 1;
  const MarkerSpinFit fit = fit_marker_spin(f.t, f.marker, 0, last, kGravity_m_s2);
  ASSERT_TRUE(fit.spinning);
  EXPECT_NEAR(fit.spin_rad_s, 7.0, 0.05);
  EXPECT_NEAR(fit.radius_m, r * std::cos(M_PI / 6), 1e-3);
  EXPECT_GT(fit.parabola_rms_m, 10e-3) << "a 26 mm circle is far off any parabola";
  EXPECT_LT(fit.rms_m, 1.1 * std::sqrt(3.0) * noise) << "the circle explains all but the noise";
  // centre - truth is the constant axial offset, r sin 30 long.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i <= last; ++i) mean += fit.centre(f.t[i]) - f.centre[i];
  mean /= last + 1;
  EXPECT_NEAR(mean.norm(), r * std::sin(M_PI / 6), 1e-3);
  double worst = 0.0;
  for (int i = 0; i <= last; ++i) worst = std::max(worst, (fit.centre(f.t[i]) - f.centre[i] - mean).norm());
  EXPECT_LT(worst, 3e-4) << "what moves is the centre's parabola";
  // The marker is the centre plus the offset, to the noise.
  for (int i = 0; i <= last; i += 17)
    EXPECT_LT((fit.centre(f.t[i]) + fit.marker_offset(f.t[i]) - f.marker[i]).norm(), 5 * noise);
  EXPECT_LT((fit.velocity(0.3) - Eigen::Vector3d(0.3, -0.2, 3.5 - kGravity_m_s2 * 0.3)).norm(), 2e-3);
}

TEST(MarkerSpin, ABallThatDoesNotSpinIsLeftAlone) {
  const Flight f = spinning_flight(0.7, 7.0, 0.0, 2e-4, 2);
  const MarkerSpinFit fit = fit_marker_spin(f.t, f.marker, 0, static_cast<int>(f.t.size()) - 1, kGravity_m_s2);
  EXPECT_FALSE(fit.spinning) << "noise is no circle: rms " << fit.rms_m << " against " << fit.parabola_rms_m;
  EXPECT_EQ(fit.marker_offset(0.3), Eigen::Vector3d::Zero());
  EXPECT_LT((fit.centre(0.3) - f.centre[90]).norm(), 2e-4);
}

TEST(MarkerSpin, AnArcTooShortToShowItsCircleIsAParabola) {
  // 40 ms: half a turn would need 79 rad/s, beyond the search (60). Even
  // told to take any gain, the fit does not look.
  MarkerSpinOptions any_gain;
  any_gain.min_gain = 1.0;
  const Flight blink = spinning_flight(0.04, 7.0, 0.03, 2e-4, 3);
  const MarkerSpinFit b = fit_marker_spin(blink.t, blink.marker, 0, static_cast<int>(blink.t.size()) - 1, kGravity_m_s2, any_gain);
  EXPECT_FALSE(b.spinning);
  EXPECT_EQ(b.spin_rad_s, 0.0);
  // 0.2 s at 3 rad/s is 0.6 rad: the arc is nearly a parabola, so a circle
  // gains little (the gain test refuses it), though some circle always
  // gains something.
  const Flight f = spinning_flight(0.2, 3.0, 0.03, 2e-4, 3);
  const int last = static_cast<int>(f.t.size()) - 1;
  EXPECT_FALSE(fit_marker_spin(f.t, f.marker, 0, last, kGravity_m_s2).spinning);
  EXPECT_TRUE(fit_marker_spin(f.t, f.marker, 0, last, kGravity_m_s2, any_gain).spinning);
}

TEST(MarkerSpin, ACircleLargerThanABallIsNotASpin) {
  const Flight f = spinning_flight(0.7, 7.0, 0.08, 2e-4, 4);
  MarkerSpinOptions o;
  EXPECT_FALSE(fit_marker_spin(f.t, f.marker, 0, static_cast<int>(f.t.size()) - 1, kGravity_m_s2, o).spinning);
  o.max_radius_m = 0.1;
  EXPECT_TRUE(fit_marker_spin(f.t, f.marker, 0, static_cast<int>(f.t.size()) - 1, kGravity_m_s2, o).spinning);
}

TEST(MarkerSpin, BadInputIsRefused) {
  const Flight f = spinning_flight(0.1, 7.0, 0.03, 2e-4, 5);
  EXPECT_THROW(fit_marker_spin(f.t, f.marker, 0, 4, kGravity_m_s2), std::invalid_argument);
  EXPECT_THROW(fit_marker_spin(f.t, f.marker, 0, static_cast<int>(f.t.size()), kGravity_m_s2), std::invalid_argument);
  std::vector<double> back = f.t;
  back[3] = back[2];
  EXPECT_THROW(fit_marker_spin(back, f.marker, 0, 10, kGravity_m_s2), std::invalid_argument);
  MarkerSpinOptions o;
  o.min_gain = 0.5;
  EXPECT_THROW(fit_marker_spin(f.t, f.marker, 0, 10, kGravity_m_s2, o), std::invalid_argument);
  EXPECT_THROW(fit_marker_spin(f.t, f.marker, 0, 10, -kGravity_m_s2), std::invalid_argument);
}

}  // namespace
}  // namespace vigil::sim
