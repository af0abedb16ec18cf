// Raw SSL bytes (a log record or a datagram) -> the core's inputs: camera
// frames and geometry. Undecodable payloads are counted, never fatal.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/measurements/camera_frame.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include "ssl_vision_legacy.pb.h"
#include "ssl_vision_wrapper.pb.h"

#include <cstdint>
#include <string_view>

namespace vigil {

struct VisionDecodeCounters {
  std::uint64_t packets = 0;
  std::uint64_t detections = 0;
  std::uint64_t geometries = 0;
  std::uint64_t undecodable = 0;
};

class VisionDecoder {
 public:
  /// Decodes a payload of log type 4 (SSL_WrapperPacket) or 2 (legacy).
  /// Returns false when it does not parse (counted). After a true return,
  /// has_frame()/has_geometry() say what the packet held.
  bool decode(std::int32_t log_type, std::string_view payload, TimeNs receive_time_ns);

  bool has_frame() const { return has_frame_; }
  bool has_geometry() const { return has_geometry_; }
  const CameraFrame& frame() const { return frame_; }
  const FieldGeometry& geometry() const { return geometry_; }
  const VisionDecodeCounters& counters() const { return counters_; }

 private:
  SSL_WrapperPacket wrapper_;
  RoboCup2014Legacy::Geometry::SSL_WrapperPacket legacy_;
  CameraFrame frame_;
  FieldGeometry geometry_;
  bool has_frame_ = false, has_geometry_ = false;
  VisionDecodeCounters counters_;
};

}  // namespace vigil
