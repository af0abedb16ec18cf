// The whole offline path per camera packet, as `vigil replay` runs it: read
// the log, decode and sanitise, track, encode the tracked frame, write the
// output log. On a simulated 30 s capture of passes (the size of the shared
// grSim captures: 4 cameras at 60 Hz, 8 robots per team), written once per
// process. Beside it in the same run: the tracker alone on the same
// packets, so the I/O and encoding share reads as a ratio.
#include "vigil/ssl/pipeline/replay_to_log.h"

#include "vigil/ssl/pipeline/sim_capture.h"
#include "vigil/ssl/sim/ssl_scenario.h"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include <unistd.h>

namespace vigil {
namespace {

class Capture {
 public:
  Capture() {
    const auto dir = std::filesystem::temp_directory_path() / ("vigil_bench_replay_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    dir_ = dir.string();
    const sim::SimOutput s = sim::run_scenario(sim::scenario("passes", 7, 30.0));
    write_sim_capture(s, in(), dir_ + "/passes");
    inputs_ = load_vision_inputs(in());
    for (const VisionInput& i : inputs_.inputs) packets_ += i.frame.has_value();
  }
  ~Capture() { std::filesystem::remove_all(dir_); }
  std::string in() const { return dir_ + "/passes.log"; }
  std::string out() const { return dir_ + "/tracked.log"; }
  const VisionInputs& inputs() const { return inputs_; }
  std::int64_t packets() const { return packets_; }

 private:
  std::string dir_;
  VisionInputs inputs_;
  std::int64_t packets_ = 0;
};

const Capture& capture() {
  static const Capture c;
  return c;
}

void per_packet_counters(benchmark::State& state, std::int64_t packets) {
  state.counters["packets"] = static_cast<double>(packets);
  // Seconds per packet (printed with an SI prefix: 4.3u is 4.3 us).
  state.counters["time/packet"] = benchmark::Counter(
      static_cast<double>(packets), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_ReplayWholePath(benchmark::State& state) {
  const Capture& c = capture();
  const TrackedFrameSource source{"bench", "vigil"};
  for (auto _ : state) {
    Tracker tracker;
    const ReplayToLogResult r = replay_to_log(c.in(), c.out(), tracker, source, nullptr);
    if (static_cast<std::int64_t>(r.tracked_frames) != c.packets()) {
      state.SkipWithError("the replay did not track every packet");
      break;
    }
  }
  per_packet_counters(state, c.packets());
}
BENCHMARK(BM_ReplayWholePath)->Unit(benchmark::kMillisecond);

// The same packets, decoded beforehand: tracking only.
void BM_ReplayTrackingOnly(benchmark::State& state) {
  const Capture& c = capture();
  for (auto _ : state) {
    Tracker tracker;
    std::uint64_t outputs = 0;
    run_inputs(c.inputs().inputs, tracker, [&](const OutputTag&, const WorldState&) { ++outputs; });
    benchmark::DoNotOptimize(outputs);
  }
  per_packet_counters(state, c.packets());
}
BENCHMARK(BM_ReplayTrackingOnly)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vigil
