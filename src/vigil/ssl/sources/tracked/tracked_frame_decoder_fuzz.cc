// libFuzzer: tracked frames from any tracker, as `vigil view` receives them.
#include "vigil/ssl/sources/tracked/tracked_frame_decoder.h"

#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  vigil::DecodedTrackedFrame frame;
  vigil::TrackedFrameCounters counters;
  vigil::decode_tracked_frame(std::string_view(reinterpret_cast<const char*>(data), size), frame, counters);
  return 0;
}
