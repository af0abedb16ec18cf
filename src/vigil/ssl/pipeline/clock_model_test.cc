// The clock model against sources whose clocks are known: an offset, a
// drift of up to 5 % either way, latency jitter, a clock step each way,
// packets that arrive in bursts, and times that are not numbers.
#include "vigil/ssl/pipeline/clock_model.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace vigil {
namespace {

/// A vision source: four cameras at 60 Hz stamping on a clock that runs
/// (1 - drift) times as fast as the receiver's and starts at an offset;
/// every packet is late by 1 ms plus an exponential jitter.
struct Source {
  double drift = 0.0, offset_s = 1000.0, jitter_mean_s = 0.003, min_latency_s = 0.001;
  double step_at_s = -1, step_s = 0.0;  // the source clock jumps by step_s at this wall time
  std::mt19937 rng{7};

  double capture_clock(double wall_s) const {
    return (wall_s - offset_s) * (1.0 - drift) + (step_at_s >= 0 && wall_s >= step_at_s ? step_s : 0.0);
  }
  /// The source's clock at receive time r, less the smallest latency: what
  /// a perfect model maps r to (the smallest latency is not observable).
  double ideal(double r) const { return capture_clock(r - min_latency_s); }

  template <typename Each>
  void run(double from_s, double to_s, Each&& each) {
    std::exponential_distribution<double> jitter(1.0 / jitter_mean_s);
    for (double w = from_s; w < to_s; w += 1.0 / 60.0)
      for (int camera = 0; camera < 4; ++camera) {
        const double capture = w + 0.0005 * camera;
        each(capture + min_latency_s + jitter(rng), capture_clock(capture));
      }
  }
};

double worst_error_s(ClockModel& model, Source& source, double from_s, double to_s, double check_after_s) {
  double worst = 0.0;
  source.run(from_s, to_s, [&](double r, double c) {
    model.observe(r, c);
    if (r > check_after_s) worst = std::max(worst, std::abs(model.to_capture(r) - source.ideal(r)));
  });
  return worst;
}

TEST(ClockModel, FollowsOffsetAndDriftUpToFivePercentThroughJitter) {
  for (const double drift : {0.0, 0.02, 0.05, -0.05, 0.001}) {
    Source source;
    source.drift = drift;
    ClockModel model;
    const double worst = worst_error_s(model, source, 0.0, 20.0, 2.0);
    EXPECT_LT(worst, 0.002) << "drift " << drift << ": the mapping is off by at most 2 ms after 2 s";
    const ClockStatus s = model.status();
    EXPECT_TRUE(s.ready);
    EXPECT_NEAR(s.drift, drift, 5e-4) << "d(receive - capture)/d(receive)";
    EXPECT_NEAR(s.latency_s, 0.003 * std::log(2.0), 0.0015) << "the median jitter above the envelope";
    EXPECT_EQ(s.steps, 0u);
    EXPECT_GT(s.span_s, 7.0);
  }
}

TEST(ClockModel, TheFirstPacketGivesAnOffset) {
  ClockModel model;
  EXPECT_FALSE(model.ready());
  ASSERT_TRUE(model.observe(10.0, 4.0));
  EXPECT_TRUE(model.ready());
  EXPECT_DOUBLE_EQ(model.to_capture(10.5), 4.5);
}

TEST(ClockModel, AClockStepForwardOrBackStartsAgain) {
  for (const double step : {1.0, -0.3}) {
    Source source;
    source.drift = 0.02;
    source.step_at_s = 10.0;
    source.step_s = step;
    ClockModel model;
    worst_error_s(model, source, 0.0, 10.0, 1e9);
    EXPECT_EQ(model.status().steps, 0u);
    const double worst = worst_error_s(model, source, 10.0, 20.0, 12.5);
    EXPECT_EQ(model.status().steps, 1u) << "step " << step;
    EXPECT_LT(worst, 0.002) << "step " << step << ": followed again within 2.5 s";
  }
}

TEST(ClockModel, AStallOfTheSourceClockIsFollowedWithinTwoSeconds) {
  // grSim's clock stands still for 26 ms now and then: every packet after it
  // is 26 ms later against the envelope, too little to be a step.
  Source source;
  source.drift = 0.02;
  source.step_at_s = 10.0;
  source.step_s = -0.026;
  ClockModel model;
  worst_error_s(model, source, 0.0, 10.0, 1e9);
  const double worst = worst_error_s(model, source, 10.0, 20.0, 11.5);
  EXPECT_LT(worst, 0.002) << "followed again within 1.5 s";
  EXPECT_EQ(model.status().steps, 0u);
  EXPECT_GE(model.status().shifts, 1u);
  EXPECT_NEAR(model.status().drift, 0.02, 5e-4) << "the drift is kept";

  // Without following the rise, the envelope waits for the old points to
  // age out of the horizon: the mapping stays about 26 ms ahead for seconds.
  Source again;
  again.drift = 0.02;
  again.step_at_s = 10.0;
  again.step_s = -0.026;
  ClockModel slow(ClockModelOptions{.shift_s = 1e9});
  worst_error_s(slow, again, 0.0, 10.0, 1e9);
  EXPECT_GT(worst_error_s(slow, again, 10.0, 14.0, 11.5), 0.01);
}

TEST(ClockModel, PacketsArrivingInBurstsAreMappedByTheEarliestArrivals) {
  // Every packet of each 97 ms is held back and delivered at its end, as a
  // congested network or a paused sender does: only the last of a burst
  // arrives almost on time, and, the bursts' period not being a multiple of
  // the frames', now and then one right after its capture.
  Source source;
  source.drift = -0.03;
  ClockModel model;
  std::vector<std::pair<double, double>> held;
  double worst = 0.0, release_at = 0.097;
  source.run(0.0, 15.0, [&](double r, double c) {
    if (r > release_at) {
      for (auto [hr, hc] : held) model.observe(release_at, hc);
      if (release_at > 3.0) worst = std::max(worst, std::abs(model.to_capture(release_at) - source.ideal(release_at)));
      held.clear();
      release_at += 0.097;
    }
    held.emplace_back(r, c);
  });
  EXPECT_LT(worst, 0.005) << "bounded by the smallest latency of the bursts' last packets (a few ms)";
  EXPECT_EQ(model.status().steps, 0u);
}

TEST(ClockModel, TimesThatAreNotNumbersAreCountedAndIgnored) {
  ClockModel model;
  ASSERT_TRUE(model.observe(10.0, 4.0));
  EXPECT_FALSE(model.observe(std::numeric_limits<double>::quiet_NaN(), 4.1));
  EXPECT_FALSE(model.observe(10.1, std::numeric_limits<double>::infinity()));
  EXPECT_EQ(model.status().rejected, 2u);
  EXPECT_EQ(model.status().points, 1u);
  EXPECT_DOUBLE_EQ(model.to_capture(11.0), 5.0);
}

TEST(ClockModel, AReceiveClockThatGoesBackStartsAgain) {
  ClockModel model;
  for (int i = 0; i < 200; ++i) model.observe(100.0 + i / 60.0, 50.0 + i / 60.0);
  // The receiving host's clock is set back 10 s, and vision's with it: the
  // offset is the same, only the receive time went back.
  for (int i = 0; i < 3; ++i) model.observe(90.0 + i / 60.0, 40.0 + i / 60.0);
  EXPECT_EQ(model.status().steps, 1u);
  EXPECT_NEAR(model.to_capture(90.1), 40.1, 1e-9);
}

TEST(ClockModel, AStrayPacketOrALatePacketAfterASilenceIsNoStep) {
  ClockModel model;
  for (int i = 0; i < 600; ++i) model.observe(100.0 + i / 60.0, 50.0 + i / 60.0);  // offset 50 s
  model.observe(110.0, 110.0);  // a packet stamped a minute ahead: set aside
  // Vision pauses for 2 s; the packets after it are held up 200 ms and
  // come in a burst, then on time again.
  for (int k = 0; k <= 100; ++k) model.observe(std::max(112.2 + 0.001 * k, 112.0 + k / 60.0), 62.0 + k / 60.0);
  EXPECT_EQ(model.status().steps, 0u);
  EXPECT_EQ(model.status().set_aside, 1u);
  EXPECT_NEAR(model.to_capture(115.0), 65.0, 1e-6);
}

}  // namespace
}  // namespace vigil
