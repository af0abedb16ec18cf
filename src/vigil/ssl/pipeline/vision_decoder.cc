#include "vigil/ssl/pipeline/vision_decoder.h"

#include "vigil/ssl/sources/log/log_format.h"
#include "vigil/ssl/sources/vision/vision_convert.h"
#include "vigil/ssl/sources/vision/vision_decode.h"

namespace vigil {

bool VisionDecoder::decode(std::int32_t log_type, std::string_view payload, TimeNs receive_time_ns) {
  has_frame_ = has_geometry_ = false;
  ++counters_.packets;
  const double t_receive_s = ns_to_s(receive_time_ns);
  // Both wrappers carry the same detection message; only the geometry differs.
  auto take = [&](const auto& wrapper) {
    if (wrapper.has_detection()) {
      ssl::to_camera_frame(wrapper.detection(), t_receive_s, frame_);
      has_frame_ = true;
    }
    if (wrapper.has_geometry()) {
      geometry_ = ssl::to_field_geometry(wrapper.geometry());
      has_geometry_ = true;
    }
  };
  const bool legacy = log_type == static_cast<std::int32_t>(log::MessageType::kVision2010);
  const bool ok = legacy ? ssl::decode_legacy_wrapper(payload, legacy_) : ssl::decode_wrapper(payload, wrapper_);
  if (!ok) {
    ++counters_.undecodable;
    return false;
  }
  if (legacy) take(legacy_);
  else take(wrapper_);
  counters_.detections += has_frame_;
  counters_.geometries += has_geometry_;
  return true;
}

}  // namespace vigil
