// The tracker's work per camera packet on a Division A scene (22 robots, up
// to 3 balls with false ones, 4 unsynchronised cameras), beside the protobuf
// decoding of the same packets, so the figures compare within one run.
#include "vigil/ssl/world/tracker.h"

#include "vigil/ssl/pipeline/vision_decoder.h"
#include "vigil/ssl/sim/ssl_scenario.h"
#include "vigil/ssl/sources/vision/vision_convert.h"

#include "ssl_vision_wrapper.pb.h"

#include <benchmark/benchmark.h>

namespace vigil {
namespace {

const sim::SimOutput& scene() {
  static const sim::SimOutput s = [] {
    sim::ScenarioOptions o = sim::scenario("match", 4, 20.0);
    o.robots_per_team = 11;
    o.false_ball_rate_hz = 2.0;
    return sim::run_scenario(o);
  }();
  return s;
}

void BM_TrackerPerPacket(benchmark::State& state) {
  const sim::SimOutput& s = scene();
  Tracker tracker;
  tracker.set_geometry(s.geometry);
  const double span = s.packets.back().frame.t_capture_s - s.packets.front().frame.t_capture_s + 1.0 / 60.0;
  CameraFrame f;
  std::size_t i = 0;
  double shift = 0.0;
  for (auto _ : state) {
    f = s.packets[i].frame;
    f.t_capture_s += shift;
    tracker.add_frame(f);
    if (++i == s.packets.size()) {  // go round again, later in time
      i = 0;
      shift += span;
    }
  }
  state.counters["packets/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["robots"] = 22;
}
BENCHMARK(BM_TrackerPerPacket);

// Baseline in the same run: parse one SSL_WrapperPacket of the same scene and
// convert it to a CameraFrame (what any consumer of SSL-Vision pays).
void BM_DecodePerPacket(benchmark::State& state) {
  const sim::SimOutput& s = scene();
  std::vector<std::string> bytes;
  SSL_WrapperPacket p;
  for (std::size_t k = 0; k < 2000 && k < s.packets.size(); ++k) {
    p.Clear();
    ssl::to_detection_frame(s.packets[k].frame, *p.mutable_detection());
    bytes.push_back(p.SerializeAsString());
  }
  VisionDecoder decoder;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(decoder.decode(4, bytes[i], 0));
    if (++i == bytes.size()) i = 0;
  }
  state.counters["packets/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodePerPacket);

void BM_StateAt(benchmark::State& state) {
  const sim::SimOutput& s = scene();
  Tracker tracker;
  tracker.set_geometry(s.geometry);
  for (std::size_t k = 0; k < 4000; ++k) tracker.add_frame(s.packets[k].frame);
  WorldState w;
  double dt = 0.0;
  for (auto _ : state) {
    tracker.state_at(tracker.time() + dt, w);
    dt += 1e-6;
    benchmark::DoNotOptimize(w.balls.data());
  }
}
BENCHMARK(BM_StateAt);

}  // namespace
}  // namespace vigil
