// `vigil log info FILE [--json]` and `vigil log cat FILE [--type N] [--json]`:
// look into SSL log files. Both print everything good they find, then exit
// 0 when the file read to its end, 2 when a problem stopped the reading, 1
// when the file cannot be opened or is not an SSL log.
#include "vigil/cli/command_registry.h"
#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/ssl/sources/log/log_summary.h"
#include "vigil/ssl/sources/vision/vision_decode.h"

#include <fmt/format.h>
#include <google/protobuf/util/json_util.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <ctime>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace vigil::cli {
namespace {

// Keys in the order written (and proto field order in decoded messages).
using json = nlohmann::ordered_json;

// A log with a problem is a failure at run time (the README's exit-code
// rule), whether it cannot be opened or breaks off half way.
constexpr int kExitProblem = 1;
constexpr int kExitCannotRead = 1;

struct LogOptions {
  std::string path;
  bool json = false;
  std::vector<int> types;  // cat: only these types; empty = all
};

// "SSL_VISION_2014", or "TYPE_<n>" for a type outside 0..6.
std::string type_label(std::int32_t type) {
  if (type >= 0 && type < log::kNumMessageTypes) return std::string(log::message_type_name(type));
  return fmt::format("TYPE_{}", type);
}

// ns since the epoch as "1700000000.123456789" (exact, no rounding).
std::string seconds_text(TimeNs t_ns) {
  const char* sign = t_ns < 0 ? "-" : "";
  const std::uint64_t a = t_ns < 0 ? 0 - static_cast<std::uint64_t>(t_ns) : static_cast<std::uint64_t>(t_ns);
  return fmt::format("{}{}.{:09}", sign, a / 1000000000u, a % 1000000000u);
}

// "2024-07-18T09:30:12.345Z" (UTC).
std::string utc_text(TimeNs t_ns) {
  const std::time_t s = static_cast<std::time_t>(t_ns / 1000000000);
  std::tm tm{};
  if (t_ns < 0 || gmtime_r(&s, &tm) == nullptr) return seconds_text(t_ns) + " s";
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return fmt::format("{}.{:03}Z", buf, (t_ns / 1000000) % 1000);
}

[[noreturn]] void fail(std::string_view command, std::string_view why, int code) {
  fmt::print(stderr, "vigil log {}: {}\n", command, why);
  throw CLI::RuntimeError(code);
}

// ---- info -------------------------------------------------------------------

json summary_json(const std::string& path, const log::LogSummary& s) {
  json types = json::object();
  for (int t = 0; t < log::kNumMessageTypes; ++t) types[type_label(t)] = s.records_per_type[static_cast<std::size_t>(t)];
  types["other"] = s.records_other_type;
  json cameras = json::array();
  for (const auto& [id, c] : s.cameras) {
    cameras.push_back({{"camera_id", id},
                       {"packets", c.packets},
                       {"first_frame", c.first_frame},
                       {"last_frame", c.last_frame},
                       {"frame_gaps", c.frame_gaps},
                       {"t_capture_first_s", c.t_capture_first_s},
                       {"t_capture_last_s", c.t_capture_last_s},
                       {"median_frame_interval_s", c.median_frame_interval_s},
                       {"frame_rate_hz", c.frame_rate_hz()}});
  }
  const log::GeometrySummary& g = s.geometry;
  json geometry = {{"packets", g.packets},
                   {"calibrations", g.calibrations},
                   {"calibrated_cameras", g.calibrated_cameras},
                   {"ball_models", g.ball_models()},
                   {"straight_two_phase", nullptr},
                   {"chip_fixed_loss", nullptr}};
  if (g.straight_two_phase) {
    const auto& m = *g.straight_two_phase;
    geometry["straight_two_phase"] = {
        {"acc_slide_m_s2", m.acc_slide_m_s2}, {"acc_roll_m_s2", m.acc_roll_m_s2}, {"k_switch", m.k_switch}};
  }
  if (g.chip_fixed_loss) {
    const auto& m = *g.chip_fixed_loss;
    geometry["chip_fixed_loss"] = {{"damping_xy_first_hop", m.damping_xy_first_hop},
                                   {"damping_xy_other_hops", m.damping_xy_other_hops},
                                   {"damping_z", m.damping_z}};
  }
  json j = {{"file", path},
            {"compressed", s.compressed},
            {"version", s.version},
            {"bytes", s.bytes_read},
            {"records", s.records},
            {"records_per_type", types},
            {"detection_packets", s.detection_packets},
            {"cameras", cameras},
            {"tracked_frames", s.tracked_frames},
            {"receive_time_ns", nullptr},
            {"t_capture_s", nullptr},
            {"geometry", geometry},
            {"undecodable", s.undecodable},
            {"first_undecodable_offset", nullptr},
            {"index", {{"entries", s.index_entries}, {"status", s.index_status}}},
            {"problem", nullptr}};
  if (s.receive_first_ns) {
    j["receive_time_ns"] = {{"first", *s.receive_first_ns},
                            {"last", *s.receive_last_ns},
                            {"span_s", ns_to_s(*s.receive_last_ns - *s.receive_first_ns)}};
  }
  if (s.t_capture_min_s) {
    j["t_capture_s"] = {{"min", *s.t_capture_min_s},
                        {"max", *s.t_capture_max_s},
                        {"span", *s.t_capture_max_s - *s.t_capture_min_s}};
  }
  if (s.first_undecodable_offset) j["first_undecodable_offset"] = *s.first_undecodable_offset;
  if (s.problem) j["problem"] = {{"offset", s.problem->offset}, {"message", s.problem->message}};
  return j;
}

void print_summary(const std::string& path, const log::LogSummary& s) {
  fmt::print("{}: SSL log version {}, {}, {} bytes{}\n", path, s.version, s.compressed ? "gzip" : "plain",
             s.bytes_read, s.compressed ? " uncompressed" : "");
  fmt::print("records: {}\n", s.records);
  for (int t = 0; t < log::kNumMessageTypes; ++t) {
    const auto n = s.records_per_type[static_cast<std::size_t>(t)];
    if (n > 0) fmt::print("  {:<2} {:<24} {}\n", t, type_label(t), n);
  }
  if (s.records_other_type > 0) fmt::print("     {:<24} {}\n", "other types", s.records_other_type);
  fmt::print("vision detections: {} packets from {} camera{}\n", s.detection_packets, s.cameras.size(),
             s.cameras.size() == 1 ? "" : "s");
  for (const auto& [id, c] : s.cameras) {
    fmt::print("  camera {}: {} packets, frames {}..{} ({} skipped), ", id, c.packets, c.first_frame, c.last_frame,
               c.frame_gaps);
    if (c.median_frame_interval_s > 0) {
      fmt::print("{:.2f} Hz (median frame interval {:.3f} ms)\n", c.frame_rate_hz(), c.median_frame_interval_s * 1e3);
    } else {
      fmt::print("frame rate unknown\n");
    }
  }
  if (s.tracked_frames > 0 || s.records_per_type[5] > 0) fmt::print("tracked frames: {}\n", s.tracked_frames);
  if (s.receive_first_ns) {
    fmt::print("receive time: {} .. {} ({:.3f} s)\n", utc_text(*s.receive_first_ns), utc_text(*s.receive_last_ns),
               ns_to_s(*s.receive_last_ns - *s.receive_first_ns));
  }
  if (s.t_capture_min_s) {
    fmt::print("t_capture: {:.6f} s .. {:.6f} s ({:.3f} s)\n", *s.t_capture_min_s, *s.t_capture_max_s,
               *s.t_capture_max_s - *s.t_capture_min_s);
  }
  const log::GeometrySummary& g = s.geometry;
  if (g.packets == 0) {
    fmt::print("geometry: none\n");
  } else {
    fmt::print("geometry: {} packets, {} camera calibrations for {} cameras ({}), {} ball models\n", g.packets,
               g.calibrations, g.calibrated_cameras.size(), fmt::join(g.calibrated_cameras, ", "), g.ball_models());
    if (g.straight_two_phase) {
      const auto& m = *g.straight_two_phase;
      fmt::print("  straight two-phase: acc_slide {} m/s^2, acc_roll {} m/s^2, k_switch {}\n", m.acc_slide_m_s2,
                 m.acc_roll_m_s2, m.k_switch);
    }
    if (g.chip_fixed_loss) {
      const auto& m = *g.chip_fixed_loss;
      fmt::print("  chip fixed loss: damping xy first hop {}, xy other hops {}, z {}\n", m.damping_xy_first_hop,
                 m.damping_xy_other_hops, m.damping_z);
    }
  }
  fmt::print("undecodable payloads: {}", s.undecodable);
  if (s.first_undecodable_offset) fmt::print(" (first at byte {})", *s.first_undecodable_offset);
  fmt::print("\n");
  if (s.index_status.empty()) {
    fmt::print("index: {} entries\n", s.index_entries);
  } else {
    fmt::print("index: {}\n", s.index_status);
  }
  if (s.problem) {
    fmt::print("problem: at byte {}: {}\n", s.problem->offset, s.problem->message);
  } else {
    fmt::print("problem: none, read to the end\n");
  }
}

void run_info(const LogOptions& o) {
  log::LogSummary s;
  try {
    s = log::summarize_log(o.path);
  } catch (const std::exception& e) {
    fail("info", e.what(), kExitCannotRead);
  }
  if (o.json) {
    fmt::print("{}\n", summary_json(o.path, s).dump());
  } else {
    print_summary(o.path, s);
  }
  std::fflush(stdout);
  if (s.problem) fail("info", s.problem->message, kExitProblem);
}

// ---- cat --------------------------------------------------------------------

// The decoded message of a type 2, 4 or 5 payload as JSON; an "error" field
// when it does not decode. Other types get nothing.
class RecordDecoder {
 public:
  void add_to(const log::LogRecord& r, json& line) {
    const google::protobuf::Message* message = nullptr;
    bool ok = true;
    switch (static_cast<log::MessageType>(r.type)) {
      case log::MessageType::kVision2014:
        ok = ssl::decode_wrapper(r.payload, wrapper_);
        message = &wrapper_;
        break;
      case log::MessageType::kVision2010:
        ok = ssl::decode_legacy_wrapper(r.payload, legacy_);
        message = &legacy_;
        break;
      case log::MessageType::kTracker2020:
        ok = ssl::decode_tracker_wrapper(r.payload, tracker_);
        message = &tracker_;
        break;
      default:
        return;
    }
    if (!ok) {
      line["error"] = fmt::format("payload of {} bytes does not decode as {}", r.payload.size(),
                                  message->GetDescriptor()->full_name());
      return;
    }
    std::string text;
    google::protobuf::util::JsonPrintOptions options;
    options.preserve_proto_field_names = true;
    const auto status = google::protobuf::util::MessageToJsonString(*message, &text, options);
    if (!status.ok()) {
      line["error"] = fmt::format("cannot convert to JSON: {}", status.ToString());
      return;
    }
    line["message"] = json::parse(text);
  }

 private:
  SSL_WrapperPacket wrapper_;
  RoboCup2014Legacy::Geometry::SSL_WrapperPacket legacy_;
  tracked::TrackerWrapperPacket tracker_;
};

void run_cat(const LogOptions& o) {
  std::unique_ptr<log::LogReader> reader;
  try {
    reader = std::make_unique<log::LogReader>(o.path);
  } catch (const std::exception& e) {
    fail("cat", e.what(), kExitCannotRead);
  }
  RecordDecoder decoder;
  log::LogRecord r;
  while (reader->next(r)) {
    if (!o.types.empty() && std::find(o.types.begin(), o.types.end(), r.type) == o.types.end()) continue;
    if (o.json) {
      json line = {{"offset", r.offset},
                   {"receive_time_ns", r.receive_time_ns},
                   {"type", r.type},
                   {"type_name", type_label(r.type)},
                   {"size", r.payload.size()}};
      decoder.add_to(r, line);
      fmt::print("{}\n", line.dump());
    } else {
      fmt::print("{} {} {} {}\n", r.offset, seconds_text(r.receive_time_ns), type_label(r.type), r.payload.size());
    }
  }
  std::fflush(stdout);
  if (reader->problem()) fail("cat", reader->problem()->message, kExitProblem);
}

// ---- registration -----------------------------------------------------------

void setup_log(CLI::App& app) {
  auto* log_cmd = app.add_subcommand("log", "Look into SSL log files (plain or gzip'ed)");
  log_cmd->require_subcommand(1);

  auto info_opts = std::make_shared<LogOptions>();
  auto* info = log_cmd->add_subcommand(
      "info", "Summarise a log: records per type, cameras and frame rates, time spans, geometry, problems");
  info->add_option("file", info_opts->path, "SSL log file (.log or .log.gz)")->required()->check(CLI::ExistingFile);
  info->add_flag("--json", info_opts->json, "Print one JSON object instead of text");
  info->callback([info_opts] { run_info(*info_opts); });

  auto cat_opts = std::make_shared<LogOptions>();
  auto* cat = log_cmd->add_subcommand(
      "cat", "One line per record: byte offset, receive time (s), type, payload size");
  cat->add_option("file", cat_opts->path, "SSL log file (.log or .log.gz)")->required()->check(CLI::ExistingFile);
  cat->add_option("--type", cat_opts->types, "Only records of this message type (0..6; repeatable)");
  cat->add_flag("--json", cat_opts->json, "One JSON object per line, with the decoded message for types 2, 4, 5");
  cat->callback([cat_opts] { run_cat(*cat_opts); });
}

}  // namespace

VIGIL_REGISTER_COMMAND(setup_log);

}  // namespace vigil::cli
