// vigil sim SCENARIO --out OUT.log [--truth PREFIX] [--seed N] [--duration S]
// Writes a deterministic SSL scenario as a standard log, and its ground truth
// as PREFIX.sim_ball.csv / PREFIX.sim_robots.csv (the grSim captures'
// layout; PREFIX defaults to OUT without ".log").
// vigil sim juggle ... renders juggling image datasets instead: `vigil` hands
// it to vigil-stereo (cli/main.cc, cli/stereo/cmd_sim_juggle.cc).
#include "vigil/cli/command_registry.h"
#include "vigil/core/progress.h"
#include "vigil/ssl/sim/ssl_scenario.h"
#include "vigil/ssl/pipeline/sim_capture.h"

#include <fmt/format.h>

#include <cmath>

#include <iostream>
#include <memory>
#include <stdexcept>

namespace vigil::cli {
namespace {

struct SimArgs {
  std::string scenario, out, truth;
  std::uint64_t seed = 1;
  double duration_s = 60.0;
  bool quiet = false;
};

std::string strip_log_suffix(const std::string& path) {
  for (const char* ext : {".log.gz", ".log"}) {
    const std::string e = ext;
    if (path.size() > e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0)
      return path.substr(0, path.size() - e.size());
  }
  return path;
}

int run_sim(const SimArgs& a) {
  sim::ScenarioOptions o;
  try {
    o = sim::scenario(a.scenario, a.seed, a.duration_s);
  } catch (const std::invalid_argument& e) {  // an unknown scenario: misused
    std::cerr << "vigil sim: " << e.what() << "\n";
    return 2;
  }
  // A bar on a terminal, a line per tenth in a log file (core/progress.h).
  ProgressMeter meter("simulating " + a.scenario, "s", std::cerr, ProgressMeter::style_for_stderr(a.quiet));
  const auto total = static_cast<std::size_t>(std::ceil(a.duration_s));
  auto progress = [&](double f) { meter.update(static_cast<std::size_t>(std::floor(f * total)), total); };
  const sim::SimOutput s = sim::run_scenario(o, progress);

  const std::string prefix = a.truth.empty() ? strip_log_suffix(a.out) : a.truth;
  const SimCaptureSummary written = write_sim_capture(s, a.out, prefix);
  const std::size_t geometries = written.geometry_packets;
  if (!a.quiet)
    std::cout << fmt::format("sim {} (seed {}): {:.1f} s, {} detection packets and {} geometry packets -> {}; "
                             "truth -> {}.sim_ball.csv, {}.sim_robots.csv\n",
                             a.scenario, a.seed, a.duration_s, s.packets.size(), geometries, a.out, prefix, prefix);
  return 0;
}

void setup_sim(CLI::App& app) {
  auto args = std::make_shared<SimArgs>();
  CLI::App* cmd = app.add_subcommand("sim", "Simulate an SSL scenario: a standard vision log plus ground truth");
  std::string names;
  for (const auto& n : sim::scenario_names()) names += (names.empty() ? "" : ", ") + n;
  cmd->add_option("scenario", args->scenario, "one of: " + names + " (or: juggle SCENARIO ..., see vigil sim juggle --help)")
      ->required();
  cmd->add_option("--out", args->out, "output SSL log")->required();
  cmd->add_option("--truth", args->truth, "truth file prefix (default: OUT without .log)");
  cmd->add_option("--seed", args->seed, "random seed; the same seed gives a byte-identical log");
  cmd->add_option("--duration", args->duration_s, "simulated seconds")->check(CLI::Range(0.1, 3600.0));
  cmd->add_flag("--quiet", args->quiet, "no progress or summary");
  cmd->callback([args] {
    if (const int rc = run_sim(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_sim);
}  // namespace vigil::cli
