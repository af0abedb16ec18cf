// vigil eval --live: the path a team runs, measured. A capture is played in
// real time over loopback UDP into a `vigil serve` child process, with an
// added clock drift and latency jitter if asked; every tracked frame it
// publishes is received and scored against the truth at the frame's own
// timestamp (ssl/eval/live_eval.h), beside `vigil replay` of the same
// packets scored the same way.
#pragma once

#include <string>

namespace vigil::cli {

struct LiveEvalArgs {
  std::string capture;       // PREFIX: PREFIX.log, PREFIX.sim_ball.csv
  std::string config;        // tracker options for serve and replay
  std::string json;          // write the figures here
  std::string series;        // write each live frame's ball error here (CSV)
  double duration_s = 0.0;   // play only the first this many seconds (0: all)
  double drift = 0.0;        // added: vision's clock runs this much slower (0.02: 2 %)
  double jitter_ms = 0.0;    // added: mean of an exponential extra latency per packet
  double rate_hz = 100.0;    // serve --rate
  std::uint64_t seed = 1;    // of the jitter
};

/// 0 done, 1 failed (message on stderr).
int run_eval_live(const LiveEvalArgs& args);

}  // namespace vigil::cli
