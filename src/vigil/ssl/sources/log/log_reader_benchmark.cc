// Log decoding throughput: records read and each SSL_WrapperPacket parsed,
// on a generated grSim-like capture (4 cameras, 8 robots per team, 1 to 3
// balls, geometry every 120 frames), plain and gzip'ed.
#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/ssl/sources/log/log_samples.h"
#include "vigil/ssl/sources/vision/vision_decode.h"

#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include <unistd.h>

namespace vigil::log {
namespace {

constexpr int kFrames = 60 * 60;  // one minute at 60 Hz: 14400 packets

// The capture, written once per process and removed at exit.
class CaptureFile {
 public:
  explicit CaptureFile(bool gzip)
      : path_((std::filesystem::temp_directory_path() /
               ("vigil_bench_capture_" + std::to_string(::getpid()) + (gzip ? ".log.gz" : ".log")))
                  .string()) {
    samples::write_records(path_, samples::capture_records(kFrames, 4, 8));
  }
  ~CaptureFile() { std::filesystem::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

const std::string& capture(bool gzip) {
  static const CaptureFile plain(false);
  static const CaptureFile compressed(true);
  return gzip ? compressed.path() : plain.path();
}

void BM_ReadAndDecode(benchmark::State& state, bool gzip) {
  const std::string& path = capture(gzip);
  LogRecord record;
  SSL_WrapperPacket packet;
  std::int64_t packets = 0;
  std::int64_t bytes = 0;
  for (auto _ : state) {
    LogReader reader(path);
    while (reader.next(record)) {
      bytes += static_cast<std::int64_t>(kRecordHeaderSize + record.payload.size());
      if (record.type == static_cast<std::int32_t>(MessageType::kVision2014) &&
          ssl::decode_wrapper(record.payload, packet)) {
        ++packets;
      }
    }
    if (reader.problem() || packets % (4 * kFrames) != 0) {
      state.SkipWithError("the generated capture did not read back whole");
      break;
    }
  }
  state.counters["packets/s"] = benchmark::Counter(static_cast<double>(packets), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(bytes);
}

BENCHMARK_CAPTURE(BM_ReadAndDecode, plain, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ReadAndDecode, gzip, true)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vigil::log
