#include "vigil/stereo/sources/image_sequence.h"
#include "vigil/stereo/sources/grey_frame.h"
#include "vigil/stereo/sources/live_camera_source.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <system_error>

namespace vigil {
namespace {

namespace fs = std::filesystem;
using image_detail::accept_frame;
using image_detail::fmt_time;
using image_detail::note;
using image_detail::parse_whole;
using image_detail::trim;
using image_detail::size_changed;
using image_detail::to_grey;

// PNG compression 1 of 9: a 1280x1024 frame writes in a few milliseconds,
// which a recorder at camera rate needs; higher levels save little on noisy
// sensor images and cost several times more.
constexpr int kPngCompression = 1;


// One usable line of times.csv.
struct TimedFrame {
  std::int64_t frame = 0;
  double t_s = 0.0;
  int line = 0;  // in times.csv, from 1
};

// Reads times.csv ("frame,t_s" then one line per frame). Lines that cannot
// be used are counted in stats->bad_times and noted: unparseable, negative
// frame, non-finite time, a frame number not above the previous one, or a
// time not after the previous one (a duplicate or a clock step backwards).
// Blank lines are ignored. Returns an error when the file cannot be used at
// all: unreadable, or without the header (then it is not a times file).
std::string read_times(const fs::path& csv, std::vector<TimedFrame>* out, ImageSourceStats* stats) {
  std::ifstream in(csv);
  if (!in) return csv.string() + ": cannot open (" + std::strerror(errno) + ")";
  std::string line;
  int line_no = 0;
  bool header = false;
  std::int64_t last_frame = -1;
  double last_t = -std::numeric_limits<double>::infinity();
  int last_line = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::string_view s = trim(line);
    if (line_no == 1 && s.substr(0, 3) == "\xEF\xBB\xBF") s.remove_prefix(3);  // a byte-order mark from Windows tools
    if (s.empty()) continue;
    if (!header) {
      if (s != "frame,t_s") {
        return csv.string() + " line " + std::to_string(line_no) + ": header is '" + std::string(s) +
               "', expected 'frame,t_s'";
      }
      header = true;
      continue;
    }
    const std::string where = csv.string() + " line " + std::to_string(line_no) + ": ";
    const auto comma = s.find(',');
    TimedFrame f;
    f.line = line_no;
    if (comma == std::string_view::npos || !parse_whole(s.substr(0, comma), &f.frame) ||
        !parse_whole(s.substr(comma + 1), &f.t_s) || f.frame < 0) {
      ++stats->bad_times;
      note(stats, where + "'" + std::string(s) + "' is not 'frame,t_s' (a frame number >= 0 and a time in s)");
      continue;
    }
    if (!std::isfinite(f.t_s)) {
      ++stats->bad_times;
      note(stats, where + "frame " + std::to_string(f.frame) + " has time " + std::string(trim(s.substr(comma + 1))) +
                      ", not a finite number");
      continue;
    }
    if (f.frame <= last_frame) {
      ++stats->bad_times;
      note(stats, where + "frame " + std::to_string(f.frame) + " comes after frame " + std::to_string(last_frame) +
                      " (line " + std::to_string(last_line) + "); frame numbers must increase");
      continue;
    }
    if (!(f.t_s > last_t)) {
      ++stats->bad_times;
      note(stats, where + "frame " + std::to_string(f.frame) + " at " + fmt_time(f.t_s) +
                      (f.t_s == last_t ? " has the same time as" : " is earlier than") + " frame " +
                      std::to_string(last_frame) + " at " + fmt_time(last_t) + " (line " + std::to_string(last_line) +
                      "); times must increase");
      continue;
    }
    last_frame = f.frame;
    last_t = f.t_s;
    last_line = line_no;
    out->push_back(f);
  }
  if (!header) return csv.string() + ": empty, expected the header 'frame,t_s'";
  return {};
}

std::string frame_name(std::int64_t frame, const std::string& ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06lld", static_cast<long long>(frame));
  return buf + ext;
}

// --- a folder of numbered frames --------------------------------------------

class ImageFolderSource final : public ImageSource {
 public:
  ImageFolderSource(fs::path folder, std::vector<TimedFrame> frames, ImageSourceStats stats)
      : folder_(std::move(folder)), frames_(std::move(frames)), stats_(std::move(stats)) {}

  std::optional<CapturedImage> next() override {
    while (pos_ < frames_.size()) {
      const TimedFrame& f = frames_[pos_++];
      fs::path file;
      std::error_code ec;
      for (const char* ext : {".png", ".pgm"}) {
        const fs::path candidate = folder_ / frame_name(f.frame, ext);
        if (fs::is_regular_file(candidate, ec)) {
          file = candidate;
          break;
        }
      }
      if (file.empty()) {
        ++stats_.unreadable;
        note(&stats_, (folder_ / frame_name(f.frame, ".png")).string() + " (or .pgm): missing, listed in times.csv line " +
                          std::to_string(f.line));
        continue;
      }
      cv::Mat raw;
      try {
        raw = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
      } catch (const cv::Exception& e) {
        raw.release();
      }
      if (raw.empty()) {
        ++stats_.unreadable;
        note(&stats_, file.string() + ": cannot decode (truncated, corrupt or not an image)");
        continue;
      }
      CapturedImage img;
      if (const std::string e = to_grey(raw, &img.grey, &stats_); !e.empty()) {
        ++stats_.unreadable;
        note(&stats_, file.string() + ": " + e);
        continue;
      }
      if (size_changed(img.grey, &size_, file.string(), &stats_)) continue;
      img.t_capture_s = f.t_s;
      img.frame = f.frame;
      ++stats_.frames;
      return img;
    }
    return std::nullopt;
  }
  const ImageSourceStats& stats() const override { return stats_; }
  std::string describe() const override {
    return "image sequence " + folder_.string() + " (" + std::to_string(frames_.size()) + " frames in times.csv)";
  }

 private:
  fs::path folder_;
  std::vector<TimedFrame> frames_;
  std::size_t pos_ = 0;
  ImageSourceStats stats_;
  cv::Size size_;
};

// --- a video file -------------------------------------------------------------

class VideoFileSource final : public ImageSource {
 public:
  VideoFileSource(fs::path file, cv::VideoCapture cap, std::optional<std::vector<TimedFrame>> times,
                  fs::path times_file, ImageSourceStats stats)
      : file_(std::move(file)),
        cap_(std::move(cap)),
        times_(std::move(times)),
        times_file_(std::move(times_file)),
        stats_(std::move(stats)) {
    const double n = cap_.get(cv::CAP_PROP_FRAME_COUNT);
    frame_count_ = std::isfinite(n) && n > 0 ? static_cast<std::int64_t>(n) : -1;
  }

  std::optional<CapturedImage> next() override {
    while (!ended_) {
      // grab() reads the next packet; only frames that have a time are
      // decoded (retrieve), so skipping is cheap.
      if (!cap_.grab()) {
        ended_ = true;
        if (frame_count_ > 0 && index_ < frame_count_) {
          note(&stats_, file_.string() + ": the video ended at frame " + std::to_string(index_) +
                            " but its header announces " + std::to_string(frame_count_) + " (truncated?)");
        }
        if (times_ && !times_->empty() && times_->back().frame >= index_) {
          note(&stats_, times_file_.string() + " lists frames up to " + std::to_string(times_->back().frame) +
                            " but " + file_.string() + " has only " + std::to_string(index_) +
                            " (a times file of another video?)");
        }
        break;
      }
      const std::int64_t index = index_++;
      double t_s = 0.0;
      if (times_) {
        while (cursor_ < times_->size() && (*times_)[cursor_].frame < index) ++cursor_;
        if (cursor_ == times_->size() || (*times_)[cursor_].frame != index) {
          ++stats_.bad_times;
          note(&stats_, file_.string() + ": frame " + std::to_string(index) + " has no usable time in " +
                            times_file_.string() + "; skipped");
          continue;
        }
        t_s = (*times_)[cursor_].t_s;
      } else {
        // The container's presentation time of the frame just grabbed.
        t_s = cap_.get(cv::CAP_PROP_POS_MSEC) * 1e-3;
        if (!std::isfinite(t_s) || !(t_s > last_t_s_)) {
          ++stats_.bad_times;
          note(&stats_, file_.string() + ": frame " + std::to_string(index) + " has container time " +
                            fmt_time(t_s) + ", not after " + fmt_time(last_t_s_) + "; skipped");
          continue;
        }
      }
      cv::Mat raw;
      if (!cap_.retrieve(raw) || raw.empty()) {
        ++stats_.unreadable;
        note(&stats_, file_.string() + ": frame " + std::to_string(index) + " cannot be decoded");
        continue;
      }
      std::optional<CapturedImage> img = accept_frame(raw, t_s, index, file_.string(), &size_, &stats_);
      if (!img) continue;
      last_t_s_ = t_s;
      return img;
    }
    return std::nullopt;
  }
  const ImageSourceStats& stats() const override { return stats_; }
  std::string describe() const override {
    return "video " + file_.string() + " (" + cap_.getBackendName() + ", times from " +
           (times_ ? times_file_.string() : std::string("the container")) + ")";
  }

 private:
  fs::path file_;
  cv::VideoCapture cap_;
  std::optional<std::vector<TimedFrame>> times_;
  fs::path times_file_;
  std::size_t cursor_ = 0;
  std::int64_t index_ = 0;
  std::int64_t frame_count_ = -1;
  double last_t_s_ = -std::numeric_limits<double>::infinity();
  bool ended_ = false;
  ImageSourceStats stats_;
  cv::Size size_;
};

std::unique_ptr<ImageSource> fail(std::string* error, std::string message) {
  if (error) *error = std::move(message);
  return nullptr;
}

}  // namespace

std::unique_ptr<ImageSource> open_image_source(const std::string& path, std::string* error) {
  if (error) error->clear();
  // Live streams (cam:N, gst:PIPELINE) are stamped at grab, not read
  // from disk: live_camera_source.h.
  if (is_live_source(path)) return open_live_source(path, error);

  const fs::path p(path);
  std::error_code ec;
  if (!fs::exists(p, ec)) return fail(error, path + ": no such file or folder");
  ImageSourceStats stats;
  if (fs::is_directory(p, ec)) {
    const fs::path csv = p / "times.csv";
    if (!fs::exists(csv, ec)) {
      return fail(error, csv.string() + ": missing; an image sequence folder needs times.csv with header 'frame,t_s'");
    }
    std::vector<TimedFrame> frames;
    if (std::string e = read_times(csv, &frames, &stats); !e.empty()) return fail(error, e);
    return std::make_unique<ImageFolderSource>(p, std::move(frames), std::move(stats));
  }

  // A video. Its times come from "<name>.times.csv" beside it (so that the
  // videos of several cameras can share a folder), else from "times.csv" in
  // its folder, else from the container.
  cv::VideoCapture cap;
  try {
    cap.open(path, cv::CAP_ANY);
  } catch (const cv::Exception& e) {
    return fail(error, path + ": OpenCV cannot open it as a video (" + e.err + ")");
  }
  if (!cap.isOpened()) {
    return fail(error, path + ": OpenCV cannot open it as a video (not a video, or no backend or codec for it)");
  }
  std::optional<std::vector<TimedFrame>> times;
  fs::path times_file;
  for (const fs::path& candidate : {fs::path(p).replace_extension(".times.csv"), p.parent_path() / "times.csv"}) {
    if (fs::is_regular_file(candidate, ec)) {
      times_file = candidate;
      times.emplace();
      if (std::string e = read_times(candidate, &*times, &stats); !e.empty()) return fail(error, e);
      break;
    }
  }
  return std::make_unique<VideoFileSource>(p, std::move(cap), std::move(times), std::move(times_file),
                                           std::move(stats));
}

// --- writer ---------------------------------------------------------------------

ImageSequenceWriter::ImageSequenceWriter(std::filesystem::path folder, std::string ext)
    : folder_(std::move(folder)), ext_(std::move(ext)) {
  if (ext_ != ".png" && ext_ != ".pgm") {
    error_ = "image sequence " + folder_.string() + ": extension '" + ext_ + "' is not .png or .pgm";
    return;
  }
  std::error_code ec;
  fs::create_directories(folder_, ec);
  if (ec) {
    error_ = "image sequence " + folder_.string() + ": cannot create the folder (" + ec.message() + ")";
    return;
  }
  const fs::path csv = folder_ / "times.csv";
  times_ = std::fopen(csv.string().c_str(), "w");
  if (!times_) {
    error_ = csv.string() + ": cannot create (" + std::strerror(errno) + ")";
    return;
  }
  if (std::fputs("frame,t_s\n", times_) < 0 || std::fflush(times_) != 0) {
    error_ = csv.string() + ": cannot write (" + std::strerror(errno) + ")";
  }
}

ImageSequenceWriter::~ImageSequenceWriter() {
  if (times_) std::fclose(times_);
}

std::string ImageSequenceWriter::write(const cv::Mat& grey, double t_capture_s) {
  if (!error_.empty()) return error_;
  const std::string file = (folder_ / frame_name(next_frame_, ext_)).string();
  if (grey.empty() || grey.type() != CV_8UC1) {
    return file + ": not written, the frame is not 8-bit grey (OpenCV type " + std::to_string(grey.type()) + ")";
  }
  // The reader skips frames whose time does not increase; refusing them
  // here keeps every written frame readable.
  if (!std::isfinite(t_capture_s) || !(t_capture_s > last_t_s_)) {
    return file + ": not written, time " + fmt_time(t_capture_s) + " is not after the previous frame's " +
           fmt_time(last_t_s_);
  }
  const std::vector<int> params = ext_ == ".png" ? std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, kPngCompression}
                                                 : std::vector<int>{cv::IMWRITE_PXM_BINARY, 1};
  bool ok = false;
  try {
    ok = cv::imwrite(file, grey, params);
  } catch (const cv::Exception& e) {
    return file + ": not written (" + e.err + ")";
  }
  if (!ok) return file + ": not written (disk full or not writable?)";
  // The image first, then its line: a crash in between leaves an unlisted
  // image, which the reader ignores, never a listed frame without an image.
  char t_buf[32];
  const auto r = std::to_chars(t_buf, t_buf + sizeof t_buf, t_capture_s);  // shortest text that reads back exactly
  *r.ptr = '\0';
  if (std::fprintf(times_, "%lld,%s\n", static_cast<long long>(next_frame_), t_buf) < 0 || std::fflush(times_) != 0) {
    return (folder_ / "times.csv").string() + ": cannot write (" + std::strerror(errno) + ")";
  }
  last_t_s_ = t_capture_s;
  ++next_frame_;
  return {};
}

// --- matcher ----------------------------------------------------------------------

FrameMatcher::FrameMatcher(std::vector<std::unique_ptr<ImageSource>> sources, double tolerance_s)
    : sources_(std::move(sources)), heads_(sources_.size()), tolerance_s_(tolerance_s) {
  if (!std::isfinite(tolerance_s) || tolerance_s < 0.0) {
    throw std::invalid_argument("FrameMatcher: tolerance_s must be finite and >= 0, got " + std::to_string(tolerance_s));
  }
  for (std::size_t i = 0; i < sources_.size(); ++i) {
    if (!sources_[i]) throw std::invalid_argument("FrameMatcher: source " + std::to_string(i) + " is null");
  }
}

// Each source delivers in increasing time, so the head frames (the next of
// each source) decide everything: if they all lie within the tolerance of
// the earliest, they are a set. Otherwise any head earlier than the latest
// head minus the tolerance can never be matched (the source holding the
// latest head only goes later) and is dropped. The choice is greedy, which
// is exact when the tolerance is below half the frame period: then no frame
// has two candidates in another camera.
std::optional<MatchedFrames> FrameMatcher::next() {
  if (sources_.empty() || ended_) return std::nullopt;
  for (;;) {
    for (std::size_t i = 0; i < sources_.size(); ++i) {
      if (heads_[i]) continue;
      heads_[i] = sources_[i]->next();
      if (!heads_[i]) {
        // One camera has ended: no further set can be complete. The frames
        // still held from the other cameras have no partner; the rest of
        // those cameras is not read.
        ended_ = true;
        for (auto& h : heads_) {
          if (h) {
            ++unmatched_;
            h.reset();
          }
        }
        return std::nullopt;
      }
    }
    double earliest = heads_[0]->t_capture_s, latest = earliest;
    for (const auto& h : heads_) {
      earliest = std::min(earliest, h->t_capture_s);
      latest = std::max(latest, h->t_capture_s);
    }
    if (latest - earliest <= tolerance_s_) {
      MatchedFrames set;
      set.t_capture_s = earliest;
      set.images.reserve(heads_.size());
      for (auto& h : heads_) {
        set.images.push_back(std::move(*h));
        h.reset();
      }
      return set;
    }
    for (auto& h : heads_) {
      if (h->t_capture_s < latest - tolerance_s_) {
        ++unmatched_;
        h.reset();
      }
    }
  }
}

}  // namespace vigil
