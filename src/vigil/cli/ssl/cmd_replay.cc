// vigil replay IN.log[.gz] --out OUT.log [--csv OUT.csv] [--config FILE]
// Offline tracking as fast as the machine allows. OUT.log holds the input
// records and, after each detection packet, one TrackerWrapperPacket (type
// 5) with timestamp = that packet's t_capture and the state estimated then.
#include "vigil/cli/command_registry.h"
#include "vigil/cli/ssl/replay_view.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/core/output_file.h"
#include "vigil/ssl/pipeline/replay_to_log.h"

#include <chrono>
#include <iostream>
#include <memory>

namespace vigil::cli {
namespace {

struct ReplayArgs {
  std::string in, out, csv, csv_robots, config;
  bool quiet = false;
  bool view = false;
  std::string http;
  double speed = 1.0;
};

int run_replay(const ReplayArgs& a) {
  refuse_to_overwrite({a.out, a.csv, a.csv_robots}, {a.in, a.config});
  Tracker tracker(tracker_options_from(a.config));
  std::unique_ptr<TracksCsvWriter> csv;
  if (!a.csv.empty() || !a.csv_robots.empty()) csv = std::make_unique<TracksCsvWriter>(a.csv, a.csv_robots);
  const auto t0 = std::chrono::steady_clock::now();
  const ReplayToLogResult replayed = replay_to_log(a.in, a.out, tracker, {make_uuid(), "vigil"}, csv.get());
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const LogReplayResult& r = replayed.read;
  const std::uint32_t out_frame = replayed.tracked_frames;
  if (!a.quiet) {
    std::cout << "replay: " << r.records << " records, " << r.decode.detections << " detection packets, "
              << r.decode.geometries << " geometry packets, " << r.decode.undecodable << " undecodable; "
              << out_frame << " tracked frames written to " << a.out << " in " << wall << " s\n";
    std::cout << tracker_summary(tracker);
  }
  if (r.problem) {
    std::cerr << "vigil replay: " << a.in << ": byte " << r.problem->offset << ": " << r.problem->message
              << " (everything before it was replayed)\n";
    return 1;
  }
  return 0;
}

void setup_replay(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand("replay", "Track a vision log offline, as fast as possible");
  cmd->add_option("input", args->in, "SSL log file (.log or .log.gz)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "output SSL log: input records plus one tracked frame per detection (required "
                                      "unless --view)");
  cmd->add_option("--csv", args->csv, "primary ball per output, SI units (docs/outputs.md)");
  cmd->add_option("--csv-robots", args->csv_robots, "every robot per output, SI units");
  cmd->add_option("--config", args->config, "tracker options, YAML (see `vigil config`)")->check(CLI::ExistingFile);
  cmd->add_flag("--quiet", args->quiet, "no summary");
  cmd->add_flag("--view", args->view,
                "play the log into the live view (a web page) instead of files: paced, with pause, step, seek and "
                "speed on the page");
  cmd->add_option("--http", args->http, "the live view's ADDR:PORT; loopback unless you name another address")
      ->default_str("127.0.0.1:8080");
  cmd->add_option("--speed", args->speed, "--view: times real time (0: as fast as the machine goes)")
      ->check(CLI::Range(0.0, 1000.0));
  cmd->callback([args] {
    if (args->view) {
      if (!args->out.empty() || !args->csv.empty() || !args->csv_robots.empty())
        throw CLI::ValidationError("--view", "plays into the live view: leave out --out, --csv and --csv-robots");
      ReplayViewArgs v{args->in, args->config, args->http.empty() ? "127.0.0.1:8080" : args->http, args->speed};
      if (const int rc = run_replay_view(v); rc != 0) throw CLI::RuntimeError(rc);
      return;
    }
    if (args->out.empty()) throw CLI::RequiredError("--out");
    if (const int rc = run_replay(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_replay);
}  // namespace vigil::cli
