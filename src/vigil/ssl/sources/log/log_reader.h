// Streaming reader for SSL log files, plain or gzip'ed (detected by magic
// bytes, not by name). Memory stays bounded by the largest record: a 1 GB log
// is never loaded whole.
//
// Bad input never throws past open(): a truncated or corrupt file ends the
// stream with problem() naming the byte offset (in the uncompressed stream),
// and every good record before it has been delivered.
#pragma once

#include "vigil/core/time.h"
#include "vigil/ssl/sources/log/log_format.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vigil::log {

struct LogRecord {
  TimeNs receive_time_ns = 0;
  std::int32_t type = 0;
  std::uint64_t offset = 0;  // byte offset of the record header in the (uncompressed) file
  std::string payload;
};

struct LogProblem {
  std::uint64_t offset = 0;  // where in the uncompressed stream the problem starts
  std::string message;       // says what was expected and what was found
};

class LogReader {
 public:
  /// Opens and checks the file header. Throws std::runtime_error with a clear
  /// message if the file cannot be opened or is not an SSL log.
  explicit LogReader(const std::string& path);
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  /// Reads the next record into out (reusing its buffer). Returns false at
  /// the end of the file or at the first problem (then problem() is set).
  /// Index records (type 6) are delivered like any other record.
  bool next(LogRecord& out);

  /// The first problem found, if any (truncation, bad size, bad gzip data).
  const std::optional<LogProblem>& problem() const;

  bool compressed() const;
  std::int32_t version() const;

  /// The record offsets of the index record when the file has one (reading
  /// it requires seeking, so only for uncompressed files; empty otherwise).
  std::vector<std::uint64_t> read_index() const;
  /// The same; when there is no usable index, says why in *why_not (when
  /// given): "compressed", "no index", or what is wrong with it.
  std::vector<std::uint64_t> read_index(std::string* why_not) const;

  /// Bytes of the (uncompressed) stream consumed so far: the offset of the
  /// next record, or where reading stopped.
  std::uint64_t position() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vigil::log
