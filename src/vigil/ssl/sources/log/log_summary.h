// What a log file holds, gathered in one streaming pass (what `vigil log
// info` prints): records per type, vision detections per camera with the
// frame rate estimated from t_capture, time spans, geometry, undecodable
// payloads, and the first read problem.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/measurements/field_geometry.h"
#include "vigil/ssl/sources/log/log_reader.h"

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace vigil::log {

struct CameraSummary {
  std::uint32_t camera_id = 0;
  std::uint64_t packets = 0;  // detection frames from this camera
  std::uint32_t first_frame = 0;
  std::uint32_t last_frame = 0;
  /// Frame numbers skipped between consecutive packets (a jump by k counts k-1).
  std::uint64_t frame_gaps = 0;
  TimeS t_capture_first_s = 0;
  TimeS t_capture_last_s = 0;
  /// Median of the positive t_capture steps between consecutive packets (to
  /// 1 us: the mean of the steps in the median's 1 us bin); 0 with fewer
  /// than two packets.
  TimeS median_frame_interval_s = 0;
  /// 1 / median_frame_interval_s; 0 when unknown.
  double frame_rate_hz() const { return median_frame_interval_s > 0 ? 1.0 / median_frame_interval_s : 0.0; }
};

struct GeometrySummary {
  std::uint64_t packets = 0;  // wrappers carrying geometry (types 2 and 4)
  /// Distinct camera ids over all calibrations seen, ascending.
  std::vector<std::uint32_t> calibrated_cameras;
  /// Camera calibrations over all packets (SSL-Vision sends all cameras in
  /// each packet, grSim one camera a packet).
  std::uint64_t calibrations = 0;
  /// Ball models of the last geometry packet that carried each.
  std::optional<BallModelStraightTwoPhase> straight_two_phase;
  std::optional<BallModelChipFixedLoss> chip_fixed_loss;
  int ball_models() const { return (straight_two_phase ? 1 : 0) + (chip_fixed_loss ? 1 : 0); }
};

struct LogSummary {
  bool compressed = false;
  std::int32_t version = 0;
  std::uint64_t records = 0;
  std::array<std::uint64_t, kNumMessageTypes> records_per_type{};
  std::uint64_t records_other_type = 0;  // type outside 0..6
  std::uint64_t bytes_read = 0;          // of the uncompressed stream, header included

  std::uint64_t detection_packets = 0;
  std::map<std::uint32_t, CameraSummary> cameras;  // by camera id
  std::uint64_t tracked_frames = 0;                // type 5 packets with a tracked frame

  /// Receive times over all records but the index (ns, Unix time).
  std::optional<TimeNs> receive_first_ns;
  std::optional<TimeNs> receive_last_ns;
  /// t_capture over all detection frames (vision clock, s).
  std::optional<TimeS> t_capture_min_s;
  std::optional<TimeS> t_capture_max_s;

  GeometrySummary geometry;

  /// Payloads of types 2, 4 and 5 that do not parse as their message.
  std::uint64_t undecodable = 0;
  std::optional<std::uint64_t> first_undecodable_offset;

  /// Index entries when the file has a usable index; else index_status says
  /// why not ("no index", "compressed", what is corrupt).
  std::size_t index_entries = 0;
  std::string index_status;

  /// The read problem that ended the pass; empty when the file read to its end.
  std::optional<LogProblem> problem;
};

/// Reads the whole file once, streaming. Throws std::runtime_error like
/// LogReader's constructor when the file cannot be opened or is not a log.
LogSummary summarize_log(const std::string& path);

}  // namespace vigil::log
