#include "vigil/stereo/sources/grey_frame.h"

#include <opencv2/imgproc.hpp>

#include <cstdio>

namespace vigil::image_detail {
namespace {
// Problems kept word for word; the counters keep counting after this.
constexpr std::size_t kMaxProblems = 20;
}  // namespace

void note(ImageSourceStats* stats, std::string problem) {
  if (stats->problems.size() < kMaxProblems) stats->problems.push_back(std::move(problem));
}

std::string fmt_time(double t_s) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g s", t_s);
  return buf;
}

std::string to_grey(const cv::Mat& in, cv::Mat* out, ImageSourceStats* stats) {
  cv::Mat m = in;
  bool converted = false;
  if (m.depth() == CV_16U) {
    // 12- and 16-bit sensors: keep the top 8 bits, which is what a
    // threshold on an 8-bit image would have seen.
    m.convertTo(m, CV_8U, 1.0 / 256.0);
    converted = true;
  } else if (m.depth() != CV_8U) {
    return "pixel depth " + std::to_string(m.depth()) + " is neither 8 nor 16 bit unsigned";
  }
  switch (m.channels()) {
    case 1:
      break;
    case 2:  // grey plus alpha
      cv::extractChannel(m, m, 0);
      converted = true;
      break;
    case 3:
      cv::cvtColor(m, m, cv::COLOR_BGR2GRAY);
      converted = true;
      break;
    case 4:
      cv::cvtColor(m, m, cv::COLOR_BGRA2GRAY);
      converted = true;
      break;
    default:
      return std::to_string(m.channels()) + " channels";
  }
  stats->converted += converted;
  *out = m;
  return {};
}

bool size_changed(const cv::Mat& grey, cv::Size* first, const std::string& what, ImageSourceStats* stats) {
  if (first->area() == 0) {
    *first = grey.size();
    return false;
  }
  if (grey.size() == *first) return false;
  ++stats->unreadable;
  note(stats, what + " is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) + " px, earlier frames " +
                  std::to_string(first->width) + "x" + std::to_string(first->height) + "; skipped");
  return true;
}

std::optional<CapturedImage> accept_frame(const cv::Mat& raw, double t_s, std::int64_t index,
                                          const std::string& label, cv::Size* size, ImageSourceStats* stats) {
  CapturedImage img;
  if (const std::string e = to_grey(raw, &img.grey, stats); !e.empty()) {
    ++stats->unreadable;
    note(stats, label + ": frame " + std::to_string(index) + ": " + e);
    return std::nullopt;
  }
  if (size_changed(img.grey, size, label + " frame " + std::to_string(index), stats)) return std::nullopt;
  img.t_capture_s = t_s;
  img.frame = index;
  ++stats->frames;
  return img;
}

}  // namespace vigil::image_detail
