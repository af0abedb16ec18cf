// vigil replay IN.log[.gz] --out OUT.log [--csv OUT.csv] [--config FILE]
// Offline tracking as fast as the machine allows. OUT.log holds the input
// records and, after each detection packet, one TrackerWrapperPacket (type
// 5) with timestamp = that packet's t_capture and the state estimated then.
#include "vigil/cli/command_registry.h"
#include "vigil/cli/ssl/tracker_cli.h"
#include "vigil/ssl/pipeline/log_replay.h"
#include "vigil/ssl/sinks/tracked_frame_encoder.h"
#include "vigil/ssl/sinks/tracks_csv.h"
#include "vigil/ssl/sources/log/log_writer.h"

#include <chrono>
#include <iostream>
#include <memory>

namespace vigil::cli {
namespace {

struct ReplayArgs {
  std::string in, out, csv, csv_robots, config;
  bool quiet = false;
};

int run_replay(const ReplayArgs& a) {
  Tracker tracker(tracker_options_from(a.config));
  log::LogWriter writer(a.out);
  std::unique_ptr<TracksCsvWriter> csv;
  if (!a.csv.empty() || !a.csv_robots.empty()) csv = std::make_unique<TracksCsvWriter>(a.csv, a.csv_robots);
  const TrackedFrameSource source{make_uuid(), "vigil"};
  vigil::tracked::TrackerWrapperPacket packet;
  std::string bytes;
  std::uint32_t out_frame = 0;

  LogReplayCallbacks cb;
  cb.on_record = [&](const log::LogRecord& r) {
    if (r.type != static_cast<int>(log::MessageType::kIndex2021)) writer.write(r.receive_time_ns, r.type, r.payload);
  };
  cb.on_output = [&](const OutputTag& tag, const WorldState& w) {
    encode_tracked_frame(w, out_frame, source, packet);
    packet.SerializeToString(&bytes);
    writer.write(tag.receive_time_ns, log::MessageType::kTracker2020, bytes);
    if (csv) csv->write(out_frame, tag.camera_id, tag.frame_number, w);
    ++out_frame;
  };
  const auto t0 = std::chrono::steady_clock::now();
  const LogReplayResult r = replay_log(a.in, tracker, cb);
  writer.close();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!a.quiet) {
    std::cout << "replay: " << r.records << " records, " << r.decode.detections << " detection packets, "
              << r.decode.geometries << " geometry packets, " << r.decode.undecodable << " undecodable; "
              << out_frame << " tracked frames written to " << a.out << " in " << wall << " s\n";
    std::cout << tracker_summary(tracker);
  }
  if (r.problem) {
    std::cerr << "vigil replay: " << a.in << ": byte " << r.problem->offset << ": " << r.problem->message
              << " (everything before it was replayed)\n";
    return 2;
  }
  return 0;
}

void setup_replay(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand("replay", "Track a vision log offline, as fast as possible");
  cmd->add_option("input", args->in, "SSL log file (.log or .log.gz)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", args->out, "output SSL log: input records plus one tracked frame per detection")->required();
  cmd->add_option("--csv", args->csv, "primary ball per output, SI units (docs/outputs.md)");
  cmd->add_option("--csv-robots", args->csv_robots, "every robot per output, SI units");
  cmd->add_option("--config", args->config, "tracker options, YAML (see `vigil config`)")->check(CLI::ExistingFile);
  cmd->add_flag("--quiet", args->quiet, "no summary");
  cmd->callback([args] {
    if (const int rc = run_replay(*args); rc != 0) throw CLI::RuntimeError(rc);
  });
}

}  // namespace
VIGIL_REGISTER_COMMAND(setup_replay);
}  // namespace vigil::cli
