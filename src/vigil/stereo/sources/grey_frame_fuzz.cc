// libFuzzer: image frames of any size, depth and channel count, as cameras
// and image files deliver them: the first bytes choose the frame's shape and
// pixel type, the rest are its pixels; every frame goes through the
// conversion to the tracker's 8-bit grey and the one-size rule.
#include "vigil/stereo/sources/grey_frame.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  static const int kTypes[] = {CV_8UC1, CV_8UC3, CV_8UC4, CV_16UC1, CV_16UC3, CV_8SC1, CV_32FC1, CV_64FC3, CV_8UC2};
  const int rows = 1 + data[0] % 64, cols = 1 + data[1] % 64;
  const int type = kTypes[data[2] % (sizeof kTypes / sizeof kTypes[0])];
  cv::Mat raw(rows, cols, type, cv::Scalar::all(0));
  const std::size_t bytes = raw.total() * raw.elemSize();
  std::memcpy(raw.data, data + 3, std::min(bytes, size - 3));
  static cv::Size first;  // across inputs, as across a camera's frames
  vigil::ImageSourceStats stats;
  const auto frame = vigil::image_detail::accept_frame(raw, 0.0, 0, "fuzz", &first, &stats);
  if (frame && (frame->grey.empty() || frame->grey.type() != CV_8UC1)) __builtin_trap();
  return 0;
}
