// libFuzzer: vision packets (SSL_WrapperPacket, 2014 and legacy 2010) through
// vigil's decoding and sanitising into the tracker, as `vigil serve` takes
// them from the network. Anything may arrive; nothing may crash, hang or
// leak, and the tracker must stay usable.
#include "vigil/ssl/pipeline/vision_decoder.h"
#include "vigil/ssl/world/tracker.h"

#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static vigil::Tracker tracker;  // one tracker across inputs, as in a match
  static vigil::VisionDecoder decoder;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  for (const std::int32_t type : {4, 2}) {  // kVision2014, kVision2010
    if (!decoder.decode(type, bytes, 0)) continue;
    if (decoder.has_geometry()) tracker.set_geometry(decoder.geometry());
    if (decoder.has_frame()) tracker.add_frame(decoder.frame());
  }
  vigil::WorldState w;
  tracker.state_at(tracker.time() + 0.01, w);
  return 0;
}
