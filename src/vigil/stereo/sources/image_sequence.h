#pragma once
// Camera frames from disk or devices: image sequences (a folder of 8-bit grey
// frames 000000.png/.pgm... with times.csv "frame,t_s"), video files, and live
// cameras (live_camera_source.h), all through OpenCV. Each frame carries its
// capture time.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "vigil/stereo/attention/image_view.h"

namespace vigil {

struct CapturedImage {
  cv::Mat grey;          // CV_8UC1, owned
  double t_capture_s = 0.0;
  std::int64_t frame = 0;  // index in its source
  ImageView view() const {
    return {grey.data, grey.cols, grey.rows, static_cast<std::ptrdiff_t>(grey.step[0])};
  }
};

struct ImageSourceStats {
  std::int64_t frames = 0;        // delivered
  std::int64_t unreadable = 0;    // files that failed to decode (skipped)
  std::int64_t bad_times = 0;     // NaN, missing or going backwards (skipped)
  std::int64_t converted = 0;     // colour frames turned grey
  std::int64_t dropped = 0;       // live frames dropped: the consumer was slower than the camera
  std::vector<std::string> problems;  // first few, for the user
};

// A stream of grey frames in capture order.
class ImageSource {
 public:
  virtual ~ImageSource() = default;
  virtual std::optional<CapturedImage> next() = 0;
  virtual const ImageSourceStats& stats() const = 0;
  virtual std::string describe() const = 0;
};

// Opens PATH as: a folder (image sequence with times.csv), a video file
// (times from times.csv beside it, else from the container), "cam:N" (a
// camera device) or "gst:PIPELINE" (a GStreamer pipeline ending in appsink);
// live ones are stamped on the steady clock at grab (live_camera_source.h).
// Errors are returned in `error`, with a null source.
// For a video V.avi the times file is V.times.csv if present (one per
// camera in a shared folder), else times.csv in its folder; its frame column
// counts the video's frames from 0 in decoding order.
std::unique_ptr<ImageSource> open_image_source(const std::string& path, std::string* error);

// Writes image sequences: frames as PNG (or PGM) and times.csv, flushed as
// it goes so that a crash keeps what was written.
class ImageSequenceWriter {
 public:
  // Creates the folder. ext is ".png" or ".pgm".
  ImageSequenceWriter(std::filesystem::path folder, std::string ext = ".png");
  ~ImageSequenceWriter();
  ImageSequenceWriter(const ImageSequenceWriter&) = delete;
  ImageSequenceWriter& operator=(const ImageSequenceWriter&) = delete;
  // Returns an error message, empty on success.
  std::string write(const cv::Mat& grey, double t_capture_s);
  std::int64_t written() const { return next_frame_; }

 private:
  std::filesystem::path folder_;
  std::string ext_;
  std::int64_t next_frame_ = 0;
  std::FILE* times_ = nullptr;
  std::string error_;  // from the constructor; every write() returns it
  double last_t_s_ = -std::numeric_limits<double>::infinity();
};

// Groups frames of several cameras that were captured together: a set is
// emitted when every camera has a frame within `tolerance_s` of the set's
// earliest time; frames with no partner are counted and dropped.
struct MatchedFrames {
  double t_capture_s = 0.0;               // earliest of the set
  std::vector<CapturedImage> images;      // one per source, in source order
};
class FrameMatcher {
 public:
  FrameMatcher(std::vector<std::unique_ptr<ImageSource>> sources, double tolerance_s);
  std::optional<MatchedFrames> next();
  std::int64_t unmatched() const { return unmatched_; }
  const std::vector<std::unique_ptr<ImageSource>>& sources() const { return sources_; }

 private:
  std::vector<std::unique_ptr<ImageSource>> sources_;
  std::vector<std::optional<CapturedImage>> heads_;
  double tolerance_s_;
  std::int64_t unmatched_ = 0;
  bool ended_ = false;  // a source ran out: no set can be complete any more
};

}  // namespace vigil
