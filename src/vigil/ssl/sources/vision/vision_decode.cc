#include "vigil/ssl/sources/vision/vision_decode.h"

#include <climits>

namespace vigil::ssl {
namespace {

// Parses, then checks the required fields (ParseFromArray would do both but
// logs every missing field to stderr).
bool parse(std::string_view bytes, google::protobuf::MessageLite& out) {
  return bytes.size() <= static_cast<std::size_t>(INT_MAX) &&
         out.ParsePartialFromArray(bytes.data(), static_cast<int>(bytes.size())) && out.IsInitialized();
}

}  // namespace

bool decode_wrapper(std::string_view bytes, SSL_WrapperPacket& out) { return parse(bytes, out); }

bool decode_legacy_wrapper(std::string_view bytes, RoboCup2014Legacy::Geometry::SSL_WrapperPacket& out) {
  return parse(bytes, out);
}

bool decode_tracker_wrapper(std::string_view bytes, vigil::tracked::TrackerWrapperPacket& out) {
  return parse(bytes, out);
}

}  // namespace vigil::ssl
