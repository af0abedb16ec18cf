#pragma once
// What every image source does to a decoded frame before delivering it:
// turn it into 8-bit grey, keep the size of the first frame, stamp it, and
// count and name what it had to skip; and the number parsing of their
// specs and times files. Shared by the file sources (image_sequence.cc) and
// the live ones (live_camera_source.cc).

#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>

#include <opencv2/core.hpp>

#include "vigil/stereo/sources/image_sequence.h"

namespace vigil::image_detail {

// s without leading blanks and trailing blanks or CR.
inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// The whole of s (blanks around it aside) as a number, or false.
template <typename T>
bool parse_whole(std::string_view s, T* out) {
  s = trim(s);
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// Records a problem word for word, the first few only; the counters in
// ImageSourceStats keep counting after that.
void note(ImageSourceStats* stats, std::string problem);

// "1.5 s", for messages.
std::string fmt_time(double t_s);

// Turns a decoded frame into 8-bit grey, counting conversions. Returns an
// error for pixel types that have no sensible grey (float images, say).
std::string to_grey(const cv::Mat& in, cv::Mat* out, ImageSourceStats* stats);

// Frames of one size: the attention code sizes its buffers for the camera,
// so a frame of another size (a different camera's file copied in, a
// resized export, a camera reconfigured mid-run) is skipped rather than
// delivered. *first is the size of the first frame (set by the first call).
bool size_changed(const cv::Mat& grey, cv::Size* first, const std::string& what, ImageSourceStats* stats);

// The common end of a decoded video or camera frame: 8-bit grey, the size of
// the first frame, stamped. nullopt when it is not usable (counted and
// noted, with label naming the source).
std::optional<CapturedImage> accept_frame(const cv::Mat& raw, double t_s, std::int64_t index,
                                          const std::string& label, cv::Size* size, ImageSourceStats* stats);

}  // namespace vigil::image_detail
