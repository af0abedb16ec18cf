// The protobuf boundary: SSL-Vision messages (mm, protocol types) become the
// estimation core's measurements (m, plain structs). Nothing else in vigil
// converts units.
#pragma once

#include "vigil/ssl/measurements/camera_frame.h"
#include "vigil/ssl/measurements/field_geometry.h"

#include "ssl_vision_detection.pb.h"
#include "ssl_vision_geometry.pb.h"
#include "ssl_vision_legacy.pb.h"

namespace vigil::ssl {

/// Fills out (reusing its buffers) from one camera's detection frame.
/// t_receive_s: arrival time on the receiver's clock (NaN if unknown).
void to_camera_frame(const SSL_DetectionFrame& in, double t_receive_s, CameraFrame& out);

/// Field size, camera centres and ball models; fields that are absent keep
/// FieldGeometry's defaults (has_ball_models says which).
FieldGeometry to_field_geometry(const SSL_GeometryData& in);
/// The 2010 geometry: field size and calibrations, no ball models.
FieldGeometry to_field_geometry(const RoboCup2014Legacy::Geometry::SSL_GeometryData& in);

/// The other direction, for the simulator and tests: SI -> SSL-Vision (mm).
void to_detection_frame(const CameraFrame& in, SSL_DetectionFrame& out);
void to_geometry_data(const FieldGeometry& in, SSL_GeometryData& out);

}  // namespace vigil::ssl
