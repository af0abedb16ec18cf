// What a simulated field costs: one camera's 1280 x 1024 image of the named
// scenarios (noise everywhere, ray casting near balls and glints), and the
// background-and-noise floor alone. Dataset writing adds PNG encoding, which
// is not measured here.
#include <benchmark/benchmark.h>

#include "vigil/stereo/sim/ball_renderer.h"
#include "vigil/stereo/sim/juggle_rig.h"

namespace vigil::sim {
namespace {

void render_scenario(benchmark::State& state, const char* name, double exposure_s) {
  const CameraRig rig = make_juggle_rig();
  JuggleOptions o;
  o.name = name;
  o.duration_s = 30.0;
  const JuggleScenario scene = make_juggle_scenario(o, rig);
  BallRenderer renderer(rig, RenderOptions{}, 1);
  cv::Mat image;
  std::int64_t frame = 0;
  long samples = 0;
  for (auto _ : state) {
    const double t = 1.0 + 0.0166 * (frame % 1500);
    const RenderStats s = renderer.render(scene, 0, frame++, t, exposure_s, image);
    samples += s.samples;
    benchmark::DoNotOptimize(image.data);
  }
  state.counters["samples_per_px"] = static_cast<double>(samples) / static_cast<double>(state.iterations());
}

void BM_RenderTwoStill(benchmark::State& s) { render_scenario(s, "two", 0.0); }
void BM_RenderTwo4ms(benchmark::State& s) { render_scenario(s, "two", 0.004); }
void BM_RenderFive4ms(benchmark::State& s) { render_scenario(s, "five", 0.004); }
void BM_RenderFive16ms(benchmark::State& s) { render_scenario(s, "five", 0.0166); }

void BM_BackgroundOnly(benchmark::State& state) {
  const CameraRig rig = make_juggle_rig();
  RenderOptions o;
  o.static_spots = 0;
  o.moving_spot = false;
  BallRenderer renderer(rig, o, 1);
  TrajectorySegment lost;
  lost.kind = SegmentKind::kLost;
  lost.t0_s = -1.0;
  lost.t1_s = 2.0;
  const JuggleScenario empty("empty", 1.0, 0.035, {{lost}}, {}, {});
  cv::Mat image;
  std::int64_t frame = 0;
  for (auto _ : state) {
    renderer.render(empty, 0, frame++, 0.0, 0.004, image);
    benchmark::DoNotOptimize(image.data);
  }
}

BENCHMARK(BM_RenderTwoStill)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderTwo4ms)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderFive4ms)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderFive16ms)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BackgroundOnly)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vigil::sim
