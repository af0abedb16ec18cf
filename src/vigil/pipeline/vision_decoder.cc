#include "vigil/pipeline/vision_decoder.h"

#include "vigil/common/units.h"
#include "vigil/sources/ssl/vision_convert.h"
#include "vigil/sources/ssl/vision_decode.h"

namespace vigil {

bool VisionDecoder::decode(std::int32_t log_type, std::string_view payload, TimeNs receive_time_ns) {
  has_frame_ = has_geometry_ = false;
  ++counters_.packets;
  const double t_receive_s = ns_to_s(receive_time_ns);
  if (log_type == 2) {
    if (!ssl::decode_legacy_wrapper(payload, legacy_)) {
      ++counters_.undecodable;
      return false;
    }
    if (legacy_.has_detection()) {
      ssl::to_camera_frame(legacy_.detection(), t_receive_s, frame_);
      has_frame_ = true;
    }
    if (legacy_.has_geometry()) {
      // The 2010 geometry carries field size and calibrations; no ball models.
      geometry_ = FieldGeometry{};
      geometry_.field_length_m = mm_to_m(legacy_.geometry().field().field_length());
      geometry_.field_width_m = mm_to_m(legacy_.geometry().field().field_width());
      for (const auto& c : legacy_.geometry().calib()) {
        CameraCalibration cc;
        cc.camera_id = static_cast<int>(c.camera_id());
        if (c.has_derived_camera_world_tx() && c.has_derived_camera_world_ty() && c.has_derived_camera_world_tz())
          cc.p_FC_m = Eigen::Vector3d(mm_to_m(c.derived_camera_world_tx()), mm_to_m(c.derived_camera_world_ty()),
                                      mm_to_m(c.derived_camera_world_tz()));
        geometry_.cameras.push_back(cc);
      }
      has_geometry_ = true;
    }
  } else {
    if (!ssl::decode_wrapper(payload, wrapper_)) {
      ++counters_.undecodable;
      return false;
    }
    if (wrapper_.has_detection()) {
      ssl::to_camera_frame(wrapper_.detection(), t_receive_s, frame_);
      has_frame_ = true;
    }
    if (wrapper_.has_geometry()) {
      geometry_ = ssl::to_field_geometry(wrapper_.geometry());
      has_geometry_ = true;
    }
  }
  counters_.detections += has_frame_;
  counters_.geometries += has_geometry_;
  return true;
}

}  // namespace vigil
