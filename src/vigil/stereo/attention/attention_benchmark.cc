// What attention buys: the window work for one stereo field (two balls, two
// cameras) beside what it replaces, OpenCV's threshold + connected
// components on both full frames, beside vigil's own full-frame search, and
// beside plain memory reading of both frames (the floor for any full-frame
// method). All on the same synthetic 1280 x 1024 scene in one run, so the
// ratios between them are what to read, not the absolute times.
//
// OpenCV runs single-threaded (like the rest) and with its own thread pool
// (threads:-1; CPU time then counts only the calling thread, so read the
// wall time).
#include <benchmark/benchmark.h>

#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "vigil/stereo/attention/full_frame_search.h"
#include "vigil/stereo/attention/test_scene.h"
#include "vigil/stereo/attention/window_manager.h"

namespace vigil {
namespace {

using attention_testing::StereoScene;

const StereoScene& scene() {
  static const StereoScene s = attention_testing::make_stereo_scene(42);
  return s;
}

constexpr int kWidth = 1280, kHeight = 1024;
constexpr double kFieldBytes = 2.0 * kWidth * kHeight;  // both cameras

// What the observer would ask: predictions a few pixels off the truth, with
// a covariance that covers that, and the expected blur.
std::vector<WindowRequest> requests(int camera) {
  std::vector<WindowRequest> q;
  for (int b = 0; b < 2; ++b) {
    const attention_testing::SceneBall& ball = scene().balls[camera][b];
    WindowRequest r;
    r.ball_id = b;
    r.predicted_px = Eigen::Vector2d(ball.cx_px + 2.0, ball.cy_px - 1.5);
    r.covariance_px2 = Eigen::Matrix2d::Identity() * 9.0;  // sigma 3 px
    r.ball_radius_px = ball.radius_px;
    r.blur_px = std::hypot(ball.blur_dx_px, ball.blur_dy_px);
    if (r.blur_px > 0) r.blur_direction = Eigen::Vector2d(ball.blur_dx_px, ball.blur_dy_px) / r.blur_px;
    q.push_back(r);
  }
  return q;
}

// (a) Place and measure the windows of one stereo field. Arg: pixel budget
// per window; the second argument scales the prediction sigma (1: a ball
// tracked well; 4: one recovering from misses, whose windows subsample);
// the third is 1 for the sub-pixel centroid's support moments (at this
// scene's background, 24 DN, plus 5 x its 7 DN noise), 0 for the binary
// moments alone.
void BM_WindowWork(benchmark::State& state) {
  WindowOptions o;
  o.pixel_budget = state.range(0);
  o.support_threshold = state.range(2) ? 60 : 0;
  const WindowManager wm(o);
  std::vector<WindowRequest> q[2] = {requests(0), requests(1)};
  for (auto& cam : q)
    for (WindowRequest& r : cam) r.covariance_px2 *= static_cast<double>(state.range(1) * state.range(1));
  std::vector<Window> windows[2];
  std::vector<WindowMeasurement> measured[2];
  long pixels = 0;
  int valid = 0;
  for (auto _ : state) {
    pixels = 0;
    valid = 0;
    for (int c = 0; c < 2; ++c) {
      wm.place_into(q[c], kWidth, kHeight, windows[c]);
      wm.measure_into(scene().image[c].view(), windows[c], measured[c]);
      for (const WindowMeasurement& m : measured[c]) {
        pixels += m.moments.pixels_examined;
        valid += m.verdict == WindowVerdict::kValid;
      }
    }
    benchmark::DoNotOptimize(measured);
  }
  if (valid != 4) state.SkipWithError("a window failed to measure its ball");
  state.counters["pixels_read"] = static_cast<double>(pixels);
  state.counters["bytes/s"] = benchmark::Counter(static_cast<double>(pixels) * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["fields/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WindowWork)
    ->Args({1200, 1, 1})
    ->Args({4096, 1, 0})
    ->Args({4096, 1, 1})
    ->Args({4096, 4, 0})
    ->Args({4096, 4, 1});

// (b) What a conventional pipeline does every field. Args: OpenCV threads
// (1, or -1 for its default pool) and the labelling algorithm: the default
// (Spaghetti in OpenCV 4.6) and BBDT, which is the faster of the two with
// statistics on this build (about 3x), so that the comparison is with
// OpenCV at its best as well as as called by default.
void BM_OpenCvThresholdAndComponents(benchmark::State& state) {
  const int previous_threads = cv::getNumThreads();
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const int algorithm = static_cast<int>(state.range(1));
  cv::Mat frames[2], binary, labels, stats, centroids;
  for (int c = 0; c < 2; ++c) {
    const auto& img = scene().image[c];
    frames[c] = cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.pixels.data()),
                        static_cast<std::size_t>(img.stride));
  }
  int components = 0;
  for (auto _ : state) {
    components = 0;
    for (const cv::Mat& f : frames) {
      cv::threshold(f, binary, 127, 255, cv::THRESH_BINARY);
      components += cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S, algorithm) - 1;
    }
    benchmark::DoNotOptimize(centroids.data);
  }
  cv::setNumThreads(previous_threads);
  state.counters["components"] = components;
  state.counters["bytes/s"] = benchmark::Counter(kFieldBytes * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["fields/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_OpenCvThresholdAndComponents)
    ->ArgNames({"threads", "ccl"})
    ->Args({1, cv::CCL_DEFAULT})
    ->Args({1, cv::CCL_BBDT})
    ->Args({-1, cv::CCL_DEFAULT})
    ->Args({-1, cv::CCL_BBDT});

// (c) vigil's full-frame search on both frames.
void BM_FullFrameSearch(benchmark::State& state) {
  BlobSearchScratch scratch;
  std::vector<Blob> blobs;
  const BlobSearchOptions o;
  int found = 0;
  for (auto _ : state) {
    found = 0;
    for (int c = 0; c < 2; ++c) {
      find_blobs(scene().image[c].view(), o, {}, scratch, blobs);
      found += static_cast<int>(blobs.size());
    }
    benchmark::DoNotOptimize(blobs.data());
  }
  state.counters["blobs"] = found;
  state.counters["bytes/s"] = benchmark::Counter(kFieldBytes * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["fields/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FullFrameSearch);

// (d) The floor: read every byte of both frames once and do nothing with
// them but a 64-bit add (four independent SSE2 accumulators, 64 bytes per
// round, so the adds never wait on each other and the loads set the pace).
// The scalar loop is the fallback without SSE2.
void BM_MemoryRead(benchmark::State& state) {
  for (auto _ : state) {
    std::uint64_t sum = 0;
    for (int c = 0; c < 2; ++c) {
      const auto& img = scene().image[c];
      for (int y = 0; y < img.height; ++y) {
        const std::uint8_t* row = img.pixels.data() + y * img.stride;
        int x = 0;
#if defined(__SSE2__)
        __m128i a0 = _mm_setzero_si128(), a1 = a0, a2 = a0, a3 = a0;
        for (; x + 64 <= img.width; x += 64) {
          a0 = _mm_add_epi64(a0, _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x)));
          a1 = _mm_add_epi64(a1, _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x + 16)));
          a2 = _mm_add_epi64(a2, _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x + 32)));
          a3 = _mm_add_epi64(a3, _mm_loadu_si128(reinterpret_cast<const __m128i*>(row + x + 48)));
        }
        const __m128i a = _mm_add_epi64(_mm_add_epi64(a0, a1), _mm_add_epi64(a2, a3));
        sum += static_cast<std::uint64_t>(_mm_cvtsi128_si64(a)) +
               static_cast<std::uint64_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(a, a)));
#endif
        for (; x + 8 <= img.width; x += 8) {
          std::uint64_t word;
          std::memcpy(&word, row + x, 8);
          sum += word;
        }
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["bytes/s"] = benchmark::Counter(kFieldBytes * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["fields/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MemoryRead);

}  // namespace
}  // namespace vigil
