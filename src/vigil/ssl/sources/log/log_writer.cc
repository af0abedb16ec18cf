#include "vigil/ssl/sources/log/log_writer.h"

#include "vigil/core/output_file.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <optional>
#include <stdexcept>
#include <vector>

namespace vigil::log {
namespace {

constexpr std::size_t kBufferBytes = 256 * 1024;

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

}  // namespace

struct LogWriter::Impl {
  std::string path;
  LogWriterOptions options;
  std::optional<OutputFile> output;  // atomic: the temporary renamed over path at close()
  int uncaught_at_start = 0;
  std::FILE* file = nullptr;  // plain
  gzFile gz = nullptr;        // gzip
  std::uint64_t pos = 0;      // uncompressed bytes written
  std::uint64_t records = 0;
  std::vector<std::uint64_t> offsets;  // with write_index only

  [[noreturn]] void fail(std::string_view what) const {
    std::string why;
    if (gz != nullptr) {
      int code = Z_OK;
      const char* msg = gzerror(gz, &code);
      why = code == Z_ERRNO ? std::strerror(errno) : msg;
    } else {
      why = std::strerror(errno);
    }
    throw std::runtime_error(fmt::format("log file {}: {} failed: {}", path, what, why));
  }

  void put(const void* bytes, std::size_t n) {
    if (n == 0) return;
    if (gz != nullptr) {
      if (gzwrite(gz, bytes, static_cast<unsigned>(n)) != static_cast<int>(n)) fail("write");
    } else if (std::fwrite(bytes, 1, n, file) != n) {
      fail("write");
    }
    pos += n;
  }

  void put_record(std::int64_t t_ns, std::int32_t type, std::string_view payload) {
    unsigned char header[kRecordHeaderSize];
    encode_record_header({t_ns, type, static_cast<std::int32_t>(payload.size())}, header);
    put(header, sizeof header);
    put(payload.data(), payload.size());
  }

  void put_index() {
    std::string payload(index_payload_size(offsets.size()), '\0');
    auto* p = reinterpret_cast<unsigned char*>(payload.data());
    for (const std::uint64_t offset : offsets) {
      store_be64(offset, p);
      p += 8;
    }
    store_be64(kRecordHeaderSize + payload.size(), p);
    std::memcpy(p + 8, kIndexMagic.data(), kIndexMagic.size());
    put_record(0, static_cast<std::int32_t>(MessageType::kIndex2021), payload);
  }

  bool open() const { return file != nullptr || gz != nullptr; }
};

LogWriter::LogWriter(const std::string& path, LogWriterOptions options) : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  w.options = options;
  w.uncaught_at_start = std::uncaught_exceptions();
  if (options.atomic) w.output.emplace(path);
  const std::string& open_path = options.atomic ? w.output->temp_path() : path;
  const bool gzip = options.gzip || ends_with(path, ".gz");
  if (gzip && options.write_index) {
    throw std::invalid_argument(fmt::format(
        "log file {}: an index can only be written to a plain (uncompressed) log; drop write_index or gzip", path));
  }
  if (gzip) {
    errno = 0;
    w.gz = gzopen(open_path.c_str(), "wb");
    if (w.gz == nullptr) {
      throw std::runtime_error(fmt::format("cannot create log file {}: {}", path,
                                           errno != 0 ? std::strerror(errno) : "zlib gzopen failed"));
    }
    gzbuffer(w.gz, kBufferBytes);
  } else {
    w.file = std::fopen(open_path.c_str(), "wb");
    if (w.file == nullptr) throw std::runtime_error(fmt::format("cannot create log file {}: {}", path, std::strerror(errno)));
    std::setvbuf(w.file, nullptr, _IOFBF, kBufferBytes);
  }
  unsigned char header[kFileHeaderSize];
  std::memcpy(header, kFileMagic.data(), kFileMagic.size());
  store_be32(static_cast<std::uint32_t>(kFileVersion), header + kFileMagic.size());
  w.put(header, sizeof header);
}

LogWriter::~LogWriter() {
  Impl& w = *impl_;
  if (std::uncaught_exceptions() > w.uncaught_at_start && w.open()) {
    // Unwinding: what was written is not a whole output. Keep the old file.
    if (w.file != nullptr) std::fclose(w.file);
    if (w.gz != nullptr) gzclose(w.gz);
    w.file = nullptr;
    w.gz = nullptr;
    if (w.output) w.output->discard();
    return;
  }
  try {
    close();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
  }
}

void LogWriter::write(TimeNs receive_time_ns, std::int32_t type, std::string_view payload) {
  Impl& w = *impl_;
  if (!w.open()) throw std::logic_error(fmt::format("log file {}: write after close", w.path));
  if (payload.size() > static_cast<std::size_t>(kMaxPayloadSize)) {
    throw std::invalid_argument(fmt::format("log file {}: payload of {} bytes exceeds the limit of {} bytes", w.path,
                                            payload.size(), kMaxPayloadSize));
  }
  if (w.options.write_index) w.offsets.push_back(w.pos);
  w.put_record(receive_time_ns, type, payload);
  ++w.records;
}

void LogWriter::flush() {
  Impl& w = *impl_;
  if (w.gz != nullptr) {
    if (gzflush(w.gz, Z_SYNC_FLUSH) != Z_OK) w.fail("flush");
  } else if (w.file != nullptr && std::fflush(w.file) != 0) {
    w.fail("flush");
  }
}

void LogWriter::close() {
  Impl& w = *impl_;
  if (!w.open()) return;
  // Whatever happens below, the file is closed exactly once.
  std::FILE* file = w.file;
  gzFile gz = w.gz;
  try {
    if (w.options.write_index) w.put_index();
  } catch (...) {
    w.file = nullptr;
    w.gz = nullptr;
    if (file != nullptr) std::fclose(file);
    if (gz != nullptr) gzclose(gz);
    if (w.output) w.output->discard();
    throw;
  }
  w.file = nullptr;
  w.gz = nullptr;
  if (gz != nullptr) {
    const int rc = gzclose(gz);
    if (rc != Z_OK) {
      if (w.output) w.output->discard();
      throw std::runtime_error(fmt::format("log file {}: close failed: {}", w.path,
                                           rc == Z_ERRNO ? std::strerror(errno) : zError(rc)));
    }
  } else if (std::fclose(file) != 0) {
    if (w.output) w.output->discard();
    throw std::runtime_error(fmt::format("log file {}: close failed: {}", w.path, std::strerror(errno)));
  }
  if (w.output) w.output->commit();
}

std::uint64_t LogWriter::records_written() const { return impl_->records; }

}  // namespace vigil::log
