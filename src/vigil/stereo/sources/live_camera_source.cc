#include "vigil/stereo/sources/live_camera_source.h"

#include <opencv2/videoio.hpp>
#include <opencv2/videoio/registry.hpp>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>
#include <charconv>
#include <limits>
#include <memory>
#include <sstream>
#include <string_view>
#include <utility>

#include "vigil/stereo/sources/grey_frame.h"

namespace vigil {
namespace {

using image_detail::accept_frame;
using image_detail::note;

// Frame times. A live frame is stamped when grab() returns, on the steady
// clock, not from the pipeline's buffer timestamps. Measured with Debian's
// OpenCV 4.6 (GStreamer 1.22, videotestsrc is-live=true at 60 Hz):
// CAP_PROP_POS_MSEC is not the grabbed buffer's timestamp but appsink's
// position query. With a consumer on time it equals the clock at the grab
// (pos - grab constant to 0.1 ms: nothing gained); with a consumer that
// lags (30 ms per frame at 60 Hz) it is the end of the newest buffer queued
// *into* appsink, which is ahead of the one pulled (the same position came
// back for three grabs in a row). And it counts from each pipeline's own
// base time, which OpenCV does not expose, so no fixed offset maps it to a
// clock that two cameras share. The grab stamp is late by the delivery
// (median 1.1 ms from writing a frame into a FIFO to its stamp through
// filesrc ! rawvideoparse ! appsink, 95 % within 3 ms, on a loaded 2-core
// machine: cli/stereo/stereo_live_test.cc) plus the exposure and transfer before
// the pipeline saw the frame, a latency the observer's delay model absorbs.
// Stamps are taken in a thread of the source's own (below), and
// `appsink drop=true max-buffers=1` is recommended so that appsink never
// hands out an old frame (measured with a consumer of 30 ms per frame at
// 60 Hz and no drop: stamps drifted 13 ms a frame late).
double grab_clock_s() { return live_clock_s(); }

std::unique_ptr<ImageSource> fail(std::string* error, std::string message) {
  if (error) *error = std::move(message);
  return nullptr;
}

// The element names of a gst-launch description ("a ! b prop=1 ! caps ! c"),
// for the error message: the first word of each link, less caps
// ("video/x-raw,...") and references to named elements ("t.").
std::string element_names(std::string_view pipeline) {
  std::string names;
  std::size_t start = 0;
  while (start <= pipeline.size()) {
    std::size_t end = pipeline.find('!', start);
    if (end == std::string_view::npos) end = pipeline.size();
    std::istringstream link{std::string(pipeline.substr(start, end - start))};
    std::string word;
    if (link >> word && word.find('/') == std::string::npos && word.back() != '.' && word.front() != '"') {
      if (!names.empty()) names += ' ';
      names += word.substr(0, word.find(','));
    }
    start = end + 1;
  }
  return names;
}

// One live stream. A thread of its own grabs, stamps and retrieves each
// frame as it arrives, so a frame's stamp does not wait for the tracker to
// finish the previous field (measured on the live test: stamped in the
// consumer's call, frames waiting behind a slow field were stamped up to a
// field late and lost their partner). Frames wait in a short queue for
// next(); when it is full the oldest is dropped (counted), which bounds the
// latency of a consumer slower than the cameras.
class LiveCameraSource final : public ImageSource {
 public:
  static constexpr std::size_t kQueue = 8;  // frames; a few fields of slack
  static constexpr std::chrono::milliseconds kStopWait{1000};

  LiveCameraSource(std::string label, std::string what, cv::VideoCapture cap)
      : what_(std::move(what)), backend_(cap.getBackendName()), shared_(std::make_shared<Shared>()) {
    shared_->label = std::move(label);
    shared_->cap = std::move(cap);
    // The thread shares the state and outlives this object if it must: a
    // grab() blocked on a camera that stopped delivering cannot be
    // interrupted safely, so it is detached (see the destructor).
    std::thread([s = shared_] { grab_loop(*s); }).detach();
  }
  // Asks the thread to stop and waits for it to end (a camera that still
  // streams answers within a frame) before the process may go on to exit:
  // a thread still inside OpenCV or GStreamer while static destructors run
  // is undefined behaviour. A thread blocked for good on a dead camera is
  // left behind after kStopWait; it holds the shared state, never this.
  ~LiveCameraSource() override {
    std::unique_lock<std::mutex> lock(shared_->mutex);
    shared_->stop = true;
    shared_->ready.wait_for(lock, kStopWait, [&] { return shared_->ended; });
  }
  LiveCameraSource(const LiveCameraSource&) = delete;
  LiveCameraSource& operator=(const LiveCameraSource&) = delete;

  std::optional<CapturedImage> next() override {
    Shared& s = *shared_;
    std::unique_lock<std::mutex> lock(s.mutex);
    s.ready.wait(lock, [&] { return !s.queue.empty() || s.ended; });
    stats_ = s.stats;
    if (s.queue.empty()) return std::nullopt;
    CapturedImage img = std::move(s.queue.front());
    s.queue.pop_front();
    return img;
  }
  // A copy taken at the last next(): the grabber thread counts in its own.
  const ImageSourceStats& stats() const override { return stats_; }
  std::string describe() const override { return what_ + " (" + backend_ + ", stamped at grab)"; }

 private:
  struct Shared {
    std::string label;  // for messages: the spec as given
    cv::VideoCapture cap;  // the grabber thread's alone
    std::mutex mutex;
    std::condition_variable ready;
    std::deque<CapturedImage> queue;  // guarded by mutex, as are the rest
    ImageSourceStats stats;
    bool ended = false, stop = false;
  };

  // An exception escaping a thread would terminate the process: what OpenCV
  // throws (a frame it cannot convert, memory) ends the stream, said.
  static void grab_loop(Shared& s) {
    try {
      grab_frames(s);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(s.mutex);
      note(&s.stats, s.label + ": the stream failed: " + e.what());
    }
    std::lock_guard<std::mutex> lock(s.mutex);
    s.ended = true;
    s.cap.release();
    s.ready.notify_all();
  }

  static void grab_frames(Shared& s) {
    std::int64_t index = 0;
    double last_t_s = -std::numeric_limits<double>::infinity();
    cv::Size size;
    for (;;) {
      if (!s.cap.grab()) {
        // End of stream (num-buffers, a file played live), a camera
        // unplugged or a pipeline error (OpenCV prints GStreamer's reason).
        std::lock_guard<std::mutex> lock(s.mutex);
        note(&s.stats, s.label + ": the stream ended after " + std::to_string(index) + " frames");
        break;
      }
      const double t_s = grab_clock_s();
      const std::int64_t i = index++;
      cv::Mat raw;
      const bool decoded = s.cap.retrieve(raw) && !raw.empty();
      std::lock_guard<std::mutex> lock(s.mutex);
      if (s.stop) break;
      if (!decoded) {
        ++s.stats.unreadable;
        note(&s.stats, s.label + ": frame " + std::to_string(i) + " cannot be decoded");
        continue;
      }
      if (!(t_s > last_t_s)) {  // two grabs within the clock's resolution
        ++s.stats.bad_times;
        note(&s.stats, s.label + ": frame " + std::to_string(i) + " has the same clock reading as the one before; skipped");
        continue;
      }
      std::optional<CapturedImage> img = accept_frame(raw, t_s, i, s.label, &size, &s.stats);
      if (!img) continue;
      if (img->grey.data == raw.data) img->grey = img->grey.clone();  // the capture reuses its buffer
      last_t_s = t_s;
      if (s.queue.size() == kQueue) {
        s.queue.pop_front();
        --s.stats.frames;
        if (++s.stats.dropped == 1)
          note(&s.stats, s.label + ": frames dropped, oldest first: the tracker is slower than the camera");
      }
      s.queue.push_back(std::move(*img));
      s.ready.notify_one();
    }
  }

  std::string what_;   // for the summary
  std::string backend_;
  std::shared_ptr<Shared> shared_;
  ImageSourceStats stats_;  // the consumer's copy
};

std::unique_ptr<ImageSource> open_device(const std::string& spec, std::string* error) {
  int device = -1;
  if (!image_detail::parse_whole(std::string_view(spec).substr(4), &device) || device < 0) {
    return fail(error, "'" + spec + "': expected cam:N with N a camera number (0 for /dev/video0)");
  }
  cv::VideoCapture cap;
  try {
    cap.open(device, cv::CAP_ANY);
  } catch (const cv::Exception& e) {
    return fail(error, spec + ": cannot open camera " + std::to_string(device) + " (" + e.err + ")");
  }
  if (!cap.isOpened()) {
    return fail(error, spec + ": cannot open camera " + std::to_string(device) +
                           " (no such device, it is in use, or OpenCV has no capture backend for it)");
  }
  return std::make_unique<LiveCameraSource>(spec, "camera " + std::to_string(device), std::move(cap));
}

std::unique_ptr<ImageSource> open_pipeline(const std::string& spec, std::string* error) {
  const std::string pipeline = spec.substr(4);
  if (pipeline.find_first_not_of(" \t") == std::string::npos) {
    return fail(error, "'" + spec + "': expected gst:PIPELINE, a GStreamer pipeline ending in appsink");
  }
  // OpenCV reads the frames from an appsink; without one it fails with a
  // less helpful message of its own.
  if (pipeline.find("appsink") == std::string::npos) {
    return fail(error, spec + ": the pipeline must end in appsink (e.g. '... ! videoconvert ! "
                              "video/x-raw,format=GRAY8 ! appsink drop=true max-buffers=1')");
  }
  if (!opencv_has_gstreamer()) {
    return fail(error, spec + ": this OpenCV has no GStreamer backend (cv::videoio_registry lists none), so it "
                              "cannot open pipelines; Debian's libopencv-videoio406 has one");
  }
  cv::VideoCapture cap;
  try {
    cap.open(pipeline, cv::CAP_GSTREAMER);
  } catch (const cv::Exception& e) {
    return fail(error, spec + ": OpenCV cannot open the GStreamer pipeline (" + e.err + ")");
  }
  if (!cap.isOpened()) {
    return fail(error, spec + ": OpenCV cannot open the GStreamer pipeline: a syntax error, an element that is "
                              "not installed (check each with gst-inspect-1.0: " + element_names(pipeline) +
                              "), a device that is absent or busy, or caps that do not fit; OpenCV's warning "
                              "above has GStreamer's reason, and gst-launch-1.0 with the same pipeline (appsink "
                              "replaced by fakesink) shows it in full");
  }
  return std::make_unique<LiveCameraSource>(spec, "GStreamer pipeline '" + pipeline + "'", std::move(cap));
}

}  // namespace

bool is_live_source(const std::string& spec) { return spec.rfind("cam:", 0) == 0 || spec.rfind("gst:", 0) == 0; }

std::unique_ptr<ImageSource> open_live_source(const std::string& spec, std::string* error) {
  if (error) error->clear();
  if (spec.rfind("cam:", 0) == 0) return open_device(spec, error);
  if (spec.rfind("gst:", 0) == 0) return open_pipeline(spec, error);
  return fail(error, "'" + spec + "': not a live source (cam:N or gst:PIPELINE)");
}

bool opencv_has_gstreamer() { return cv::videoio_registry::hasBackend(cv::CAP_GSTREAMER); }

double live_clock_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace vigil
