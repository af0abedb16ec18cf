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
};

class LogWriter {
 public:
  /// Creates (truncates) the file and writes the header. Throws
  /// std::runtime_error naming the path and the OS error on failure.
  explicit LogWriter(const std::string& path, LogWriterOptions options = {});
  ~LogWriter();  // calls close()
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  void write(TimeNs receive_time_ns, std::int32_t type, std::string_view payload);
  void write(TimeNs receive_time_ns, MessageType type, std::string_view payload) {
    write(receive_time_ns, static_cast<std::int32_t>(type), payload);
  }
  void flush();
  /// Writes the index if asked for, flushes and closes. Idempotent.
  void close();

  std::uint64_t records_written() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vigil::log
