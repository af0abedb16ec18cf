// Motion capture is the only real juggling the sensor will see, so the path
// from a Qualisys export to rendered truth must not invent or drop balls:
// linking must follow the physics, not the export's columns; flights must be
// where gravity alone acts; losses must stay losses.
#include "vigil/stereo/sim/mocap_juggling.h"

#include "vigil/stereo/sim/juggle_rig.h"
#include "vigil/core/testing/shared_data.h"
#include "vigil/core/units.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace vigil::sim {
namespace {

constexpr double kHz = 300.0;

// Ball A: at rest, lifted by the hand (40 m/s^2 for 0.1 s), thrown at
// t = 0.4 s with vz = 4 m/s, caught at z = 0.24 m on the way down, lowered to
// rest. Ball B rests beside it. Metres.
Eigen::Vector3d ball_a(double t) {
  const double t_throw = 0.4, t_lift = 0.3, a_hand = 40.0, vz = 4.0, vx = 0.368;
  const double T = 2.0 * vz / kGravity_m_s2, t_catch = t_throw + T;
  if (t < t_lift) return {0.1, 0.2, 0.04};
  if (t < t_throw) return {0.1, 0.2, 0.04 + 0.5 * a_hand * (t - t_lift) * (t - t_lift)};
  if (t < t_catch) {
    const double tau = t - t_throw;
    return {0.1 + vx * tau, 0.2, 0.24 + vz * tau - 0.5 * kGravity_m_s2 * tau * tau};
  }
  const double x = 0.1 + vx * T, tau = std::min(t - t_catch, 0.1);
  return {x, 0.2, 0.24 - vz * tau + 0.5 * a_hand * tau * tau};
}
const Eigen::Vector3d kBallB(0.5, 0.0, 0.04);
constexpr double kThrowA = 0.4, kCatchA = 0.4 + 8.0 / kGravity_m_s2;

// A's marker, 20 mm from its centre, 15 mm round a tilted spin axis and 13
// mm along it; it turns at spin_rad_s in flight only (held, the ball does
// not turn).
Eigen::Vector3d marker_offset_a(double t, double spin_rad_s) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 1.0, 0.3).normalized();
  const Eigen::Vector3d m0 = 0.015 * axis.unitOrthogonal() + 0.013 * axis;
  const double turned = spin_rad_s * (std::clamp(t, kThrowA, kCatchA) - kThrowA);
  return Eigen::AngleAxisd(turned, axis) * m0;
}

// Writes a Qualisys-style export of both balls over 2 s. Columns: base_1,
// base_2, then three unnamed. A is in column 3 until 0.6 s, unseen for 40 ms
// (in flight), then in column 5, and unseen from 1.5 to 1.8 s (at rest). B is
// in column 4 until 1.0 s, then in column 3: the columns do not follow balls.
std::filesystem::path write_export(const std::string& name, const std::string& corrupt_line = "", double spin_rad_s = 0.0) {
  const auto path = vigil::testing::temp_dir("mocap") / name;
  std::ofstream f(path);
  const int frames = 600;
  f << "NO_OF_FRAMES\t" << frames << "\nNO_OF_CAMERAS\t4\nNO_OF_MARKERS\t5\nFREQUENCY\t300\nNO_OF_ANALOG\t0\n"
    << "DESCRIPTION\t--\nDATA_INCLUDED\t3D\nMARKER_NAMES\tbase_1\tbase_2\t\t\t\n"
    << "Frame\tTime\tbase_1 X\tbase_1 Y\tbase_1 Z\tbase_2 X\tbase_2 Y\tbase_2 Z";
  for (int m = 0; m < 3; ++m) f << "\t X\t Y\t Z";
  f << "\t\n";
  auto mm = [](const Eigen::Vector3d& p) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.3f\t%.3f\t%.3f", 1e3 * p.x(), 1e3 * p.y(), 1e3 * p.z());
    return std::string(buf);
  };
  const std::string unseen = "0.000\t0.000\t0.000";
  for (int i = 0; i < frames; ++i) {
    const double t = i / kHz;
    std::string cols[3] = {unseen, unseen, unseen};
    const bool a_seen = !(t >= 0.6 && t < 0.64) && !(t >= 1.5 && t < 1.8);
    if (a_seen) cols[t < 0.6 ? 0 : 2] = mm(ball_a(t) + (spin_rad_s > 0.0 ? marker_offset_a(t, spin_rad_s) : Eigen::Vector3d::Zero()));
    cols[t < 1.0 ? 1 : 0] = mm(kBallB);
    char head[64];
    std::snprintf(head, sizeof head, "%d\t%.5f\t", i + 1, t);
    f << head << "458.418\t-659.049\t26.654\t-401.532\t-561.517\t28.583\t" << cols[0] << "\t" << cols[1] << "\t" << cols[2]
      << "\n";
    if (i == 100 && !corrupt_line.empty()) f << corrupt_line << "\n";
  }
  return path;
}

TEST(MocapJuggling, ReadsAQualisysExportInMetres) {
  const QualisysReadResult r = read_qualisys_tsv(write_export("read.tsv"));
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.data.frequency_hz, 300.0);
  ASSERT_EQ(r.data.marker_names.size(), 5u);
  EXPECT_EQ(r.data.marker_names[0], "base_1");
  EXPECT_EQ(r.data.marker_names[2], "");
  ASSERT_EQ(r.data.t_s.size(), 600u);
  EXPECT_NEAR(r.data.p_W[0][0].z(), 0.026654, 1e-12) << "millimetres become metres";
  EXPECT_TRUE(r.data.p_W[0][4].hasNaN()) << "0.000 0.000 0.000 is 'not seen'";
}

TEST(MocapJuggling, ABadLineIsNamed) {
  const QualisysReadResult r = read_qualisys_tsv(write_export("bad.tsv", "102\t0.34\t1.0\tnot-a-number"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error.find("bad.tsv:111:"), std::string::npos) << r.error;  // 9 header lines + 101 rows + 1
  EXPECT_FALSE(read_qualisys_tsv("/nonexistent/x.tsv").ok());
}

TEST(MocapJuggling, LinksByPhysicsNotColumnsAndFindsTheFlight) {
  const QualisysReadResult r = read_qualisys_tsv(write_export("link.tsv"));
  ASSERT_TRUE(r.ok()) << r.error;
  const MocapOptions o;
  const MocapJuggling m = analyse_mocap_juggling(r.data, o);
  EXPECT_EQ(m.ball_markers, 3);
  EXPECT_EQ(m.fixed_markers.size(), 2u);
  EXPECT_EQ(m.max_balls_in_a_frame, 2);
  EXPECT_EQ(m.balls, 2) << describe(m);
  // A: one track until the long loss, one after; B: one track throughout,
  // although both changed columns.
  ASSERT_EQ(m.tracks.size(), 3u) << describe(m);
  for (const MocapTrack& tr : m.tracks) {
    const bool is_b = (tr.p_W.front() - kBallB).norm() < 1e-3;
    for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
      const Eigen::Vector3d truth = is_b ? kBallB : ball_a(tr.t_s[i]);
      // (The export rounds times to 10 us: up to 30 um at the hand's speed.)
      ASSERT_LT((tr.p_W[i] - truth).norm(), 1e-4) << "track switched balls at " << tr.t_s[i];
    }
  }
  ASSERT_EQ(m.flights.size(), 1u) << describe(m);
  const MocapFlight& f = m.flights[0];
  EXPECT_NEAR(f.t0_s, 0.4, 0.03);
  EXPECT_NEAR(f.t1_s, 0.4 + 8.0 / kGravity_m_s2, 0.03);
  EXPECT_TRUE(f.start_seen);
  EXPECT_TRUE(f.end_seen);
  EXPECT_NEAR(f.a_W.z(), -kGravity_m_s2, 0.5);
  EXPECT_NEAR(f.apex_z_m, 0.24 + 16.0 / (2 * kGravity_m_s2), 0.005);

  const JuggleScenario s = mocap_scenario(m, o, 0.035);
  EXPECT_NEAR(s.duration_s(), 599 / kHz, 1e-5);
  const int a = m.flights[0].ball, b = 1 - a;
  // The 40 ms unseen in flight is bridged, on the parabola.
  const BallState in_gap = s.state(a, 0.62);
  EXPECT_TRUE(in_gap.present);
  EXPECT_TRUE(in_gap.in_flight);
  EXPECT_LT((in_gap.p_WB - ball_a(0.62)).norm(), 1e-4);
  // Elsewhere the truth follows the samples.
  for (double t : {0.1, 0.35, 0.9, 1.25, 1.9}) EXPECT_LT((s.state(a, t).p_WB - ball_a(t)).norm(), 2e-3) << t;
  EXPECT_FALSE(s.state(a, 0.1).in_flight);
  // The 0.3 s at rest is a real loss.
  EXPECT_FALSE(s.state(a, 1.65).present);
  EXPECT_TRUE(s.state(b, 1.65).present);
  EXPECT_LT((s.state(b, 1.65).p_WB - kBallB).norm(), 1e-5);
  int bridged = 0, lost = 0;
  for (const MocapGap& g : m.gaps) (g.bridged ? bridged : lost)++;
  EXPECT_EQ(bridged, 1);
  EXPECT_EQ(lost, 1);
  // Throw and catch are hand events.
  ASSERT_EQ(s.hand_events().size(), 2u);
  EXPECT_EQ(s.hand_events()[0].kind, HandEventKind::kThrow);
  EXPECT_GT(s.hand_events()[0].v_WB.z(), 3.0);
}

TEST(MocapJuggling, TheTruthIsTheBallsCentreNotItsSpinningMarker) {
  const QualisysReadResult r = read_qualisys_tsv(write_export("spin.tsv", "", 8.0));
  ASSERT_TRUE(r.ok()) << r.error;
  MocapOptions o;
  const MocapJuggling m = analyse_mocap_juggling(r.data, o);
  ASSERT_EQ(m.flights.size(), 1u) << describe(m);
  const MarkerSpinFit& spin = m.flights[0].spin;
  ASSERT_TRUE(spin.spinning) << describe(m);
  EXPECT_NEAR(spin.spin_rad_s, 8.0, 0.1);
  EXPECT_NEAR(spin.radius_m, 0.015, 1e-3);
  EXPECT_NE(describe(m).find("marker circles the centre: 8.0 rad/s"), std::string::npos) << describe(m);
  const int a = m.flights[0].ball;
  // The centre's truth is A's path plus one constant (the marker's offset
  // along the spin axis, which nothing can tell from the centre): in the
  // hands, in flight and in the flight's bridged gap alike.
  const JuggleScenario centre = mocap_scenario(m, o, 0.035);
  const Eigen::Vector3d axial = centre.state(a, 0.9).p_WB - ball_a(0.9);
  EXPECT_NEAR(axial.norm(), 0.013, 1e-3);
  for (double t : {0.45, 0.62, 0.8, 1.1})
    EXPECT_LT((centre.state(a, t).p_WB - ball_a(t) - axial).norm(), 5e-4) << t;
  EXPECT_LT((centre.state(a, 0.8).v_WB - Eigen::Vector3d(0.368, 0.0, 4.0 - kGravity_m_s2 * 0.4)).norm(), 0.02);
  // The flight's ends are where its model fits: step 3's growth alone
  // kept 10-15 ms of the lift and the catch (0.390-1.230 s), whose
  // parabola is 2.5-5.6 mm off the hand there, and the hand's path was
  // shifted by that. In the hands the offset is the marker's from the
  // parabola at the flight's first and last samples. Also after the loss:
  // a new track.
  EXPECT_NEAR(m.flights[0].t0_s, kThrowA, 0.005) << describe(m);
  EXPECT_NEAR(m.flights[0].t1_s, kCatchA, 0.005) << describe(m);
  for (double t : {0.1, 0.35, 1.25, 1.9})
    EXPECT_LT((centre.state(a, t).p_WB - ball_a(t) - axial).norm(), 1.5e-3) << t;
  // The path has no step at the throw or the catch.
  for (double t : {m.flights[0].t0_s, m.flights[0].t1_s}) {
    const BallState before = centre.state(a, t - 0.002), after = centre.state(a, t + 0.002);
    EXPECT_LT((after.p_WB - before.p_WB - 0.002 * (before.v_WB + after.v_WB)).norm(), 1e-3) << t;
  }
  ASSERT_EQ(centre.hand_events().size(), 2u);
  const HandEvent& thrown = centre.hand_events()[0];
  EXPECT_NEAR(thrown.v_WB.z(), 4.0 - kGravity_m_s2 * (thrown.t_s - kThrowA), 0.02) << "the throw's velocity is the centre's";
  // --marker-truth: the truth is the marker itself.
  o.ball_centre = false;
  const JuggleScenario marker = mocap_scenario(m, o, 0.035);
  for (double t : {0.1, 0.8, 1.1, 1.9})
    EXPECT_LT((marker.state(a, t).p_WB - ball_a(t) - marker_offset_a(t, 8.0)).norm(), 2e-3) << t;
  EXPECT_GT((marker.state(a, 0.8).p_WB - centre.state(a, 0.8).p_WB).norm(), 0.01);
}

// A recording whose axes are tilted by 1 degree and whose lengths are 2 %
// short: three throws of a ball resting between them.
QualisysTsv tilted_short_recording(const Eigen::Matrix3d& to_recording) {
  QualisysTsv d;
  d.frequency_hz = kHz;
  d.marker_names = {""};
  const double T = 0.8, rest = 0.3, vz = 0.5 * kGravity_m_s2 * T;
  for (int i = 0; i < static_cast<int>(3 * (T + rest) * kHz); ++i) {
    const double t = i / kHz, phase = std::fmod(t, T + rest) - rest;
    const double x = 0.2 * std::floor(t / (T + rest)) + (phase > 0.0 ? 0.25 * phase : 0.0);
    const double z = phase > 0.0 ? 0.1 + vz * phase - 0.5 * kGravity_m_s2 * phase * phase : 0.1;
    d.frame.push_back(i + 1);
    d.t_s.push_back(t);
    d.p_W.push_back({to_recording * Eigen::Vector3d(x, 0.3, z)});
  }
  return d;
}

TEST(MocapJuggling, ARecordingIsLevelledAndScaledByItsFlights) {
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const QualisysTsv d = tilted_short_recording(0.98 * tilt);
  MocapOptions o;
  const MocapJuggling m = analyse_mocap_juggling(d, o);
  ASSERT_EQ(m.flights.size(), 3u) << describe(m);
  EXPECT_EQ(m.gravity_flights, 3);
  EXPECT_LT((m.gravity_found_W - 0.98 * tilt * Eigen::Vector3d(0.0, 0.0, -kGravity_m_s2)).norm(), 0.02) << describe(m);
  EXPECT_NEAR(m.scale, 1.0 / 0.98, 1e-3);
  for (const MocapFlight& f : m.flights) {
    EXPECT_LT((f.a_W - Eigen::Vector3d(0.0, 0.0, -kGravity_m_s2)).norm(), 0.02) << describe(m);
    EXPECT_FALSE(f.spin.spinning);
    EXPECT_LT(f.spin.parabola_rms_m, 1e-4) << "levelled and scaled, the flights are gravity parabolas";
  }
  // The rest point is where the world had it.
  EXPECT_LT((m.tracks[0].p_W[0] - Eigen::Vector3d(0.0, 0.3, 0.1)).norm(), 1e-4);
  EXPECT_NE(describe(m).find("scaled by 1.0204"), std::string::npos) << describe(m);
  for (auto bad : {+[](MocapOptions& x) { x.calibration_min_flights = 0; },
                   +[](MocapOptions& x) { x.calibration_min_flight_s = 0.0; },
                   +[](MocapOptions& x) { x.spin_fit_trim_s = -0.01; },
                   +[](MocapOptions& x) { x.flight_end_tol_m = 0.0; },
                   +[](MocapOptions& x) { x.flight_end_tol_sigmas = -1.0; }}) {
    MocapOptions b;
    bad(b);
    EXPECT_THROW(analyse_mocap_juggling(d, b), std::invalid_argument);
  }
  // Fewer than three long flights tell too little.
  o.calibration_min_flights = 4;
  EXPECT_EQ(analyse_mocap_juggling(d, o).scale, 1.0);
  o.calibration_min_flights = 3;
  o.calibrate_gravity = false;
  const MocapJuggling raw = analyse_mocap_juggling(d, o);
  EXPECT_EQ(raw.scale, 1.0);
  EXPECT_NEAR(raw.flights[0].a_W.z(), -0.98 * kGravity_m_s2 * std::cos(M_PI / 180.0), 0.02);
}

TEST(MocapJuggling, TheSharedRecordingHoldsOneBallThrownSixTimes) {
  VIGIL_REQUIRE_SHARED(path, "real/juggling/6_throws_minimal_tracking_loss.tsv");
  const QualisysReadResult r = read_qualisys_tsv(path);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.data.frequency_hz, 300.0);
  const MocapJuggling m = analyse_mocap_juggling(r.data);
  EXPECT_EQ(m.ball_markers, 5);
  EXPECT_EQ(m.fixed_markers.size(), 6u);
  for (const std::string& n : m.fixed_markers) EXPECT_EQ(n.rfind("base_", 0), 0u) << n;
  EXPECT_EQ(m.max_balls_in_a_frame, 1);
  EXPECT_EQ(m.balls, 1) << describe(m);
  // Six throws, and one low hop (0.14 m, right after the second landing:
  // the ball bounced off the surface it landed on).
  int throws = 0;
  for (const MocapFlight& f : m.flights) {
    EXPECT_GT(f.a_W.z(), -10.5) << describe(m);
    EXPECT_LT(f.a_W.z(), -9.0) << describe(m);
    if (f.apex_z_m - f.p0_W.z() < 0.3) {
      EXPECT_LT(f.apex_z_m, 0.3) << describe(m);
      continue;
    }
    ++throws;
    // Real flights: gravity, a little less from drag; mm-level residuals
    // from the marker riding on a spinning ball.
    EXPECT_GT(f.apex_z_m, 1.3);
    EXPECT_LT(f.apex_z_m, 2.3);
    EXPECT_GT(f.t1_s - f.t0_s, 0.6);
    EXPECT_LT(f.rms_residual_m, 0.01);
  }
  EXPECT_EQ(throws, 6) << describe(m);
  // Its flights fall at 9.62 m/s^2, half a degree off its z axis: turned
  // and scaled by 1.019, they fall at 9.81 (each within 0.15); most show
  // the marker circling a spinning ball.
  EXPECT_EQ(m.gravity_flights, 6) << describe(m);
  EXPECT_NEAR(m.scale, 1.019, 0.003) << describe(m);
  std::vector<double> radii;
  for (const MocapFlight& f : m.flights) {
    if (f.t1_s - f.t0_s > 0.5) {
      EXPECT_NEAR(f.a_W.z(), -kGravity_m_s2, 0.15) << describe(m);
    }
    if (f.spin.spinning) {
      radii.push_back(f.spin.radius_m);
      EXPECT_LT(f.spin.rms_m, 0.5 * f.spin.parabola_rms_m) << describe(m);
    }
  }
  ASSERT_GE(radii.size(), 5u) << describe(m);
  std::sort(radii.begin(), radii.end());
  EXPECT_LT(radii[radii.size() / 2], 0.025) << "a marker on a juggling ball, well inside its radius: " << describe(m);
  EXPECT_LE(m.flights.size(), 7u) << describe(m);
  const JuggleScenario s = mocap_scenario(m, MocapOptions{}, 0.035);
  // A rig placed around the recorded volume sees the ball whenever the
  // truth knows where it is.
  Eigen::AlignedBox3d box = m.ball_box_W;
  const CameraRig rig = make_juggle_rig(juggle_rig_for_volume(box));
  int present = 0, seen_by_both = 0;
  for (double t = 0.0; t < s.duration_s(); t += 0.01) {
    const BallState st = s.state(0, t);
    if (!st.present) continue;
    ++present;
    bool both = true;
    for (const PinholeCamera& c : rig.cameras()) {
      const auto px = c.project(st.p_WB);
      both = both && px && c.in_image(*px);
    }
    seen_by_both += both;
  }
  EXPECT_GT(present, 1000);
  EXPECT_EQ(seen_by_both, present);
  for (const MocapFlight& f : m.flights) EXPECT_TRUE(s.state(0, 0.5 * (f.t0_s + f.t1_s)).in_flight);
}

}  // namespace
}  // namespace vigil::sim
