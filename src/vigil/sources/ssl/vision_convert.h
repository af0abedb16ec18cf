// The protobuf boundary: SSL-Vision messages (mm, protocol types) become the
// estimation core's measurements (m, plain structs). Nothing else in vigil
// converts units.
#pragma once

#include "vigil/measurements/camera_frame.h"
#include "vigil/measurements/field_geometry.h"

#include "ssl_vision_detection.pb.h"
#include "ssl_vision_geometry.pb.h"

namespace vigil::ssl {

/// Fills out (reusing its buffers) from one camera's detection frame.
/// t_receive_s: arrival time on the receiver's clock (NaN if unknown).
void to_camera_frame(const SSL_DetectionFrame& in, double t_receive_s, CameraFrame& out);

/// Field size, camera centres and ball models; fields that are absent keep
/// FieldGeometry's defaults (has_ball_models says which).
FieldGeometry to_field_geometry(const SSL_GeometryData& in);

}  // namespace vigil::ssl
