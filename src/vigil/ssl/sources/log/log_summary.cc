#include "vigil/ssl/sources/log/log_summary.h"

#include "vigil/ssl/sources/vision/vision_decode.h"

#include <algorithm>
#include <cmath>
#include <set>

namespace vigil::log {
namespace {

// Frame intervals are kept as a histogram of 1 us bins: bounded by the
// spread of intervals, not by the log length. The median is the mean of the
// intervals in the median bin, so a steady rate comes out exact.
class MedianInterval {
 public:
  void add(TimeS dt_s) {
    if (!(dt_s > 0)) return;  // repeated or out-of-order frames say nothing about the rate
    Bin& bin = bins_[std::llround(dt_s * 1e6)];
    ++bin.count;
    bin.sum_s += dt_s;
    ++n_;
  }
  TimeS median_s() const {
    std::uint64_t seen = 0;
    for (const auto& [us, bin] : bins_) {
      seen += bin.count;
      if (2 * seen >= n_) return bin.sum_s / static_cast<double>(bin.count);
    }
    return 0;
  }

 private:
  struct Bin {
    std::uint64_t count = 0;
    TimeS sum_s = 0;
  };
  std::map<long long, Bin> bins_;
  std::uint64_t n_ = 0;
};

struct CameraState {
  CameraSummary summary;
  MedianInterval intervals;
};

template <typename T>
void widen(std::optional<T>& lo, std::optional<T>& hi, T v) {
  lo = lo ? std::min(*lo, v) : v;
  hi = hi ? std::max(*hi, v) : v;
}

class Summarizer {
 public:
  explicit Summarizer(LogSummary& s) : s_(s) {}

  void add(const LogRecord& r) {
    ++s_.records;
    if (r.type >= 0 && r.type < kNumMessageTypes) {
      ++s_.records_per_type[static_cast<std::size_t>(r.type)];
    } else {
      ++s_.records_other_type;
    }
    if (r.type != static_cast<std::int32_t>(MessageType::kIndex2021)) {
      widen(s_.receive_first_ns, s_.receive_last_ns, r.receive_time_ns);
    }
    switch (static_cast<MessageType>(r.type)) {
      case MessageType::kVision2014:
        if (!ssl::decode_wrapper(r.payload, wrapper_)) return undecodable(r);
        if (wrapper_.has_detection()) add_detection(wrapper_.detection());
        if (wrapper_.has_geometry()) add_geometry(wrapper_.geometry().calib(), &wrapper_.geometry());
        return;
      case MessageType::kVision2010:
        if (!ssl::decode_legacy_wrapper(r.payload, legacy_)) return undecodable(r);
        if (legacy_.has_detection()) add_detection(legacy_.detection());
        if (legacy_.has_geometry()) add_geometry(legacy_.geometry().calib(), nullptr);
        return;
      case MessageType::kTracker2020:
        if (!ssl::decode_tracker_wrapper(r.payload, tracker_)) return undecodable(r);
        if (tracker_.has_tracked_frame()) ++s_.tracked_frames;
        return;
      default:
        return;
    }
  }

  void finish() {
    for (auto& [id, state] : cameras_) {
      state.summary.median_frame_interval_s = state.intervals.median_s();
      s_.cameras[id] = state.summary;
    }
    s_.geometry.calibrated_cameras.assign(calibrated_.begin(), calibrated_.end());
  }

 private:
  void undecodable(const LogRecord& r) {
    ++s_.undecodable;
    if (!s_.first_undecodable_offset) s_.first_undecodable_offset = r.offset;
  }

  void add_detection(const SSL_DetectionFrame& d) {
    ++s_.detection_packets;
    widen(s_.t_capture_min_s, s_.t_capture_max_s, d.t_capture());
    auto [it, fresh] = cameras_.try_emplace(d.camera_id());
    CameraSummary& c = it->second.summary;
    if (fresh) {
      c.camera_id = d.camera_id();
      c.first_frame = d.frame_number();
      c.t_capture_first_s = d.t_capture();
    } else {
      it->second.intervals.add(d.t_capture() - c.t_capture_last_s);
      const std::uint64_t frame = d.frame_number();
      if (frame > std::uint64_t{c.last_frame} + 1) c.frame_gaps += frame - c.last_frame - 1;
    }
    ++c.packets;
    c.last_frame = d.frame_number();
    c.t_capture_last_s = d.t_capture();
  }

  void add_geometry(const google::protobuf::RepeatedPtrField<SSL_GeometryCameraCalibration>& calib,
                    const SSL_GeometryData* geometry_2014) {
    GeometrySummary& g = s_.geometry;
    ++g.packets;
    g.calibrations += static_cast<std::uint64_t>(calib.size());
    for (const auto& c : calib) calibrated_.insert(c.camera_id());
    if (geometry_2014 == nullptr || !geometry_2014->has_models()) return;
    const SSL_GeometryModels& m = geometry_2014->models();
    if (m.has_straight_two_phase()) {
      const auto& p = m.straight_two_phase();
      g.straight_two_phase = BallModelStraightTwoPhase{p.acc_slide(), p.acc_roll(), p.k_switch()};
    }
    if (m.has_chip_fixed_loss()) {
      const auto& p = m.chip_fixed_loss();
      g.chip_fixed_loss = BallModelChipFixedLoss{p.damping_xy_first_hop(), p.damping_xy_other_hops(), p.damping_z()};
    }
  }

  LogSummary& s_;
  SSL_WrapperPacket wrapper_;
  RoboCup2014Legacy::Geometry::SSL_WrapperPacket legacy_;
  tracked::TrackerWrapperPacket tracker_;
  std::map<std::uint32_t, CameraState> cameras_;
  std::set<std::uint32_t> calibrated_;
};

}  // namespace

LogSummary summarize_log(const std::string& path) {
  LogReader reader(path);
  LogSummary s;
  s.compressed = reader.compressed();
  s.version = reader.version();
  Summarizer summarizer(s);
  LogRecord record;
  while (reader.next(record)) summarizer.add(record);
  summarizer.finish();
  s.problem = reader.problem();
  s.bytes_read = reader.position();
  s.index_entries = reader.read_index(&s.index_status).size();
  return s;
}

}  // namespace vigil::log
