// Writer for SSL log files (plain, or gzip'ed when the path ends in ".gz").
// flush() pushes buffered records to the OS so that a killed recorder loses
// at most what came since the last flush.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/sources/log/log_format.h"

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace vigil::log {

struct LogWriterOptions {
  /// Append an index record (type 6) at close(); plain files only.
  bool write_index = false;
  /// Force gzip even if the path does not end in ".gz".
  bool gzip = false;
  /// Write to a temporary beside the path, renamed over it by close(), so
  /// that a failed run (an exception, a kill) never leaves a truncated log
  /// where a good one was. Off for a recorder that streams for hours and
  /// flushes so that a killed one keeps what it had written.
  bool atomic = true;
};

class LogWriter {
 public:
  /// Creates the file (atomic: its temporary) and writes the header. Throws
  /// std::runtime_error naming the path and the OS error on failure.
  explicit LogWriter(const std::string& path, LogWriterOptions options = {});
  ~LogWriter();  // calls close(); while an exception unwinds, discards instead
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  void write(TimeNs receive_time_ns, std::int32_t type, std::string_view payload);
  void write(TimeNs receive_time_ns, MessageType type, std::string_view payload) {
    write(receive_time_ns, static_cast<std::int32_t>(type), payload);
  }
  void flush();
  /// Writes the index if asked for, flushes, closes and (atomic) moves the
  /// file into place. Idempotent.
  void close();

  std::uint64_t records_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vigil::log
