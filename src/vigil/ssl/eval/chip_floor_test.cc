#include "vigil/ssl/eval/chip_floor.h"

#include "vigil/ssl/sim/ssl_scenario.h"
#include "vigil/ssl/testing/vision_scene.h"
#include "vigil/core/units.h"

#include <gtest/gtest.h>

#include <cmath>

namespace vigil {
namespace {

using testing::kDt60;

constexpr double kR = 0.0215;

// Truth rows of one ball at 60 Hz: at rest, chipped at t = 0.113 s (between
// two rows) from (1, 2) at 2 m/s along x and 3 m/s up, bouncing at its
// landing (half the upward speed back) 8 ms after one row and 8.7 ms before
// the next, both of them well off the floor, hit in the air in the second
// hop (the horizontal velocity turns), and so on to the floor.
constexpr double kLaunch = 0.113;
GroundTruth chip_truth() {
  GroundTruth t;
  const double t_launch = kLaunch;
  const double vz1 = 3.0, t_land1 = t_launch + 2.0 * vz1 / kGravity_m_s2;  // ~0.717
  const double vz2 = 1.5, t_hit = t_land1 + 0.1;
  for (int k = 0; k < 90; ++k) {
    BallTruth b;
    b.frame_number = static_cast<std::uint32_t>(k);
    b.t_s = k * kDt60;
    const double tau = b.t_s - t_launch;
    if (tau <= 0.0) {
      b.p_m = Eigen::Vector3d(1.0, 2.0, kR);
    } else if (b.t_s < t_land1) {
      b.p_m = Eigen::Vector3d(1.0 + 2.0 * tau, 2.0, kR + vz1 * tau - 0.5 * kGravity_m_s2 * tau * tau);
      b.v_m_s = Eigen::Vector3d(2.0, 0.0, vz1 - kGravity_m_s2 * tau);
    } else {
      const double s = b.t_s - t_land1;
      const double x_land = 1.0 + 2.0 * (t_land1 - t_launch);
      const bool hit = b.t_s >= t_hit;
      const double vy = hit ? 1.0 : 0.0;
      b.p_m = Eigen::Vector3d(x_land + 2.0 * s, 2.0 + (hit ? vy * (b.t_s - t_hit) : 0.0),
                              std::max(kR, kR + vz2 * s - 0.5 * kGravity_m_s2 * s * s));
      b.v_m_s = Eigen::Vector3d(2.0, vy, b.p_m.z() > kR ? vz2 - kGravity_m_s2 * s : 0.0);
    }
    t.balls.push_back(b);
  }
  return t;
}

TEST(ChipFloor, FindsFlightsBouncesBetweenRowsAndHitsInTheAir) {
  const std::vector<ChipFlight> f = find_flights(chip_truth());
  ASSERT_EQ(f.size(), 2u);
  EXPECT_NEAR(f[0].t_launch_s, kLaunch, 1e-9);
  EXPECT_EQ(f[0].first_row, 7u);  // 0.1167 s, 3.7 ms after the launch: 11 mm up
  EXPECT_NEAR((f[0].p_launch_m - Eigen::Vector3d(1.0, 2.0, kR)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(f[0].launch_vz_m_s, 3.0, 1e-9);
  EXPECT_NEAR(f[0].launch_elevation_deg, std::atan2(3.0, 2.0) * 180.0 / M_PI, 1e-6);
  // The landing at 0.725 s falls between two rows, neither on the floor
  // (22 and 13 mm up): the bounce ends the first flight and starts the
  // second at the row after it.
  const double t_land1 = kLaunch + 6.0 / kGravity_m_s2;
  const GroundTruth truth = chip_truth();
  ASSERT_GT(truth.balls[43].p_m.z(), 0.025);
  ASSERT_LT(truth.balls[43].v_m_s.z(), 0.0);
  ASSERT_GT(truth.balls[44].p_m.z(), 0.025);
  EXPECT_EQ(f[0].first_row + f[0].instants, 44u);
  EXPECT_EQ(f[1].first_row, 44u);
  EXPECT_NEAR(f[1].t_launch_s, t_land1, 1e-9);
  EXPECT_NEAR(f[1].launch_vz_m_s, 1.5, 1e-9);
  // The second flight ends at the hit (0.825 s: row 50), not at its
  // landing 0.2 s later.
  EXPECT_NEAR(f[1].t_end_s, 50 * kDt60, 1e-9);
  EXPECT_EQ(f[1].instants, 6);
}

TEST(ChipFloor, SlowHopsAreNotFlights) {
  ChipFloorOptions o;
  o.min_launch_vz_m_s = 2.0;  // the 1.5 m/s hop is too slow now
  EXPECT_EQ(find_flights(chip_truth(), o).size(), 1u);
}

// The simulator's chips scenario as a capture in memory (geometry first).
VisionInputs inputs_of(const sim::SimOutput& s) {
  VisionInputs out;
  VisionInput g;
  g.geometry = s.geometry;
  out.inputs.push_back(g);
  for (const sim::SimPacket& p : s.packets) {
    VisionInput in;
    in.receive_time_ns = p.receive_time_ns;
    in.frame = p.frame;
    out.inputs.push_back(std::move(in));
  }
  return out;
}

struct BinRms {
  double floor_mm = 0.0, tracker_mm = 0.0;
  std::size_t n = 0;
};
BinRms rms_from_frame(const ChipFloorResult& r, int first_frame) {
  double f = 0.0, t = 0.0;
  BinRms b;
  for (const ChipFloorInstant& in : r.instants) {
    if (in.frames_since_launch < first_frame || !in.determined || std::isnan(in.tracker_error_m)) continue;
    f += in.floor_error_m * in.floor_error_m;
    t += in.tracker_error_m * in.tracker_error_m;
    ++b.n;
  }
  if (b.n > 0) {
    b.floor_mm = 1000.0 * std::sqrt(f / static_cast<double>(b.n));
    b.tracker_mm = 1000.0 * std::sqrt(t / static_cast<double>(b.n));
  }
  return b;
}

// Noise-free projections of the simulator's chips (no braking in the air
// there): the fit from the true launch is the flight itself, so the floor
// must be exact once a flight has a few frames. This checks the whole chain
// (flights from the truth, oracle association, the projection model, the
// MAP search) against a case whose answer is known.
TEST(ChipFloor, NoiseFreeProjectionsPinEveryFlightDown) {
  sim::ScenarioOptions so = sim::scenario("chips", 7, 12.0);
  so.noise_xy_m = 0.0;
  so.capture_jitter_s = 0.0;
  const sim::SimOutput s = sim::run_scenario(so);
  ChipFloorOptions o;
  o.flight_braking_m_s2 = 0.0;
  o.elevation_sigma_deg = 0.0;  // the prior would pull a noise-free fit off a flight steeper or flatter than its mean
  const ChipFloorResult r = chip_floor(inputs_of(s), s.truth, TrackerOptions{}, o);
  ASSERT_GE(r.flights.size(), 3u);
  const BinRms late = rms_from_frame(r, 6);
  ASSERT_GT(late.n, 50u);
  EXPECT_LT(late.floor_mm, 1.0) << late.floor_mm;
  // Every flight, not only on average.
  for (const ChipFloorInstant& in : r.instants) {
    if (in.frames_since_launch >= 6 && in.determined) {
      EXPECT_LT(in.floor_error_m, 0.003) << "flight " << in.flight << " at " << in.t_s;
    }
  }
}

// With the simulator's noise (3 mm) the oracle, which knows each launch,
// stays well below the tracker on the flights: seed 7, 30 s, measured 18.9
// (with the flights' angle spread as its prior) against 37.9 mm in flight,
// and 9.2 against 17.2 mm over the capture with the floor in place of the
// tracker in flight.
TEST(ChipFloor, OnSimulatedChipsTheOracleIsBelowTheTracker) {
  const sim::SimOutput s = sim::run_scenario(sim::scenario("chips", 7, 30.0));
  ChipFloorOptions o;
  o.flight_braking_m_s2 = 0.0;
  const ChipFloorResult r = chip_floor(inputs_of(s), s.truth, TrackerOptions{}, o);
  ASSERT_GE(r.flights.size(), 10u);
  std::size_t determined = 0;
  for (const ChipFloorInstant& in : r.instants) determined += in.determined ? 1 : 0;
  EXPECT_GT(determined, r.instants.size() * 8 / 10);
  const BinRms all = rms_from_frame(r, 1);
  EXPECT_LT(all.floor_mm, 0.6 * all.tracker_mm) << all.floor_mm << " vs " << all.tracker_mm;
  const BinRms late = rms_from_frame(r, 20);
  EXPECT_LT(late.floor_mm, 10.0) << late.floor_mm;
  EXPECT_GT(r.capture_instants, 1500u);
  const std::string table = format_chip_floor(r, o);
  EXPECT_NE(table.find("capture ("), std::string::npos) << table;

  // Knowing each kick's own angle the oracle knows far more (measured 4.6
  // mm in flight).
  o.elevation_per_flight = true;
  const ChipFloorResult each = chip_floor(inputs_of(s), s.truth, TrackerOptions{}, o);
  EXPECT_DOUBLE_EQ(each.elevation_sigma_deg, 1.0);
  const BinRms each_all = rms_from_frame(each, 1);
  EXPECT_LT(each_all.floor_mm, 0.5 * all.floor_mm) << each_all.floor_mm << " vs " << all.floor_mm;
}

}  // namespace
}  // namespace vigil
