// Decoding SSL wire messages from raw bytes (a UDP datagram or a log record
// payload). Each function parses into `out` (reusing its storage) and returns
// false when the bytes are not a complete message of that type (bad wire
// data or a required field missing); `out` is then unspecified.
#pragma once

#include "ssl_tracked.pb.h"
#include "ssl_vision_legacy.pb.h"
#include "ssl_vision_wrapper.pb.h"

#include <string_view>

namespace vigil::ssl {

/// SSL_WrapperPacket (port 10006/10020, log type 4 SSL_VISION_2014).
bool decode_wrapper(std::string_view bytes, SSL_WrapperPacket& out);

/// The 2010 wrapper (port 10005, log type 2 SSL_VISION_2010).
bool decode_legacy_wrapper(std::string_view bytes, RoboCup2014Legacy::Geometry::SSL_WrapperPacket& out);

/// TrackerWrapperPacket (port 10010, log type 5 SSL_VISION_TRACKER_2020).
bool decode_tracker_wrapper(std::string_view bytes, vigil::tracked::TrackerWrapperPacket& out);

}  // namespace vigil::ssl
