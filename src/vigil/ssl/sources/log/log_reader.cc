#include "vigil/ssl/sources/log/log_reader.h"

#include <fmt/format.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vigil::log {
namespace {

// Raw reads and inflated output go through buffers of this size; with the
// current payload they are all the memory a reader holds.
constexpr std::size_t kBufferBytes = 256 * 1024;
// Payloads grow in steps of this size, so a corrupt size field that still
// passes kMaxPayloadSize costs memory only for bytes that really follow.
constexpr std::size_t kPayloadStepBytes = 1024 * 1024;

bool pread_all(int fd, void* dst, std::size_t n, std::uint64_t offset) {
  auto* p = static_cast<char*>(dst);
  while (n > 0) {
    const ssize_t got = ::pread(fd, p, n, static_cast<off_t>(offset));
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    p += got;
    n -= static_cast<std::size_t>(got);
    offset += static_cast<std::uint64_t>(got);
  }
  return true;
}

// "SSL_LOG_FILE" or, for other bytes, a C-escaped rendering of them.
std::string printable(const unsigned char* bytes, std::size_t n) {
  std::string s = "\"";
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = bytes[i];
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      s += static_cast<char>(c);
    } else {
      s += fmt::format("\\x{:02x}", c);
    }
  }
  return s + "\"";
}

}  // namespace

// The byte source (plain file or inflated gzip stream) and the record parser
// on top of it. `pos` counts uncompressed bytes handed out; every problem
// offset is in those terms.
struct LogReader::Impl {
  std::string path;
  int fd = -1;
  bool gzip = false;
  std::int32_t version = 0;

  std::vector<unsigned char> raw;      // bytes read from the file
  std::vector<unsigned char> inflated; // gzip only: decompressed bytes
  const unsigned char* avail = nullptr;
  std::size_t avail_len = 0;
  std::uint64_t raw_pos = 0;  // file bytes read so far
  std::uint64_t pos = 0;      // stream bytes consumed so far

  z_stream zs{};
  bool zs_ready = false;
  bool member_ended = false;    // inflate reached the end of a gzip member
  bool member_started = false;  // the current member produced output
  int members_done = 0;         // gzip members read to their end

  bool source_ended = false;
  std::string source_error;  // why the source ended early; empty at a clean end
  bool done = false;
  std::optional<LogProblem> problem;

  ~Impl() {
    if (zs_ready) inflateEnd(&zs);
    if (fd >= 0) ::close(fd);
  }

  void end_source(std::string why) {
    source_ended = true;
    if (source_error.empty()) source_error = std::move(why);
  }

  // Reads file bytes into `raw`; 0 at the end of the file or on error.
  std::size_t read_raw() {
    while (true) {
      const ssize_t got = ::read(fd, raw.data(), raw.size());
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) {
        end_source(fmt::format("read error at file byte {}: {}", raw_pos, std::strerror(errno)));
        return 0;
      }
      raw_pos += static_cast<std::uint64_t>(got);
      return static_cast<std::size_t>(got);
    }
  }

  bool fill_plain() {
    const std::size_t got = read_raw();
    if (got == 0) {
      source_ended = true;
      return false;
    }
    avail = raw.data();
    avail_len = got;
    return true;
  }

  std::uint64_t compressed_pos() const { return raw_pos - zs.avail_in; }

  bool fill_gzip() {
    while (true) {
      if (zs.avail_in == 0) {
        const std::size_t got = source_ended ? 0 : read_raw();
        if (source_ended) return false;
        if (got == 0) {
          if (member_ended) {
            source_ended = true;
          } else {
            end_source(fmt::format("gzip stream cut short: the compressed file ends after {} bytes "
                                   "without the end of the gzip stream",
                                   raw_pos));
          }
          return false;
        }
        zs.next_in = raw.data();
        zs.avail_in = static_cast<uInt>(got);
      }
      if (member_ended) {  // more input after a member: another member follows
        inflateReset(&zs);
        member_ended = false;
        member_started = false;
      }
      const std::uint64_t at = compressed_pos();
      zs.next_out = inflated.data();
      zs.avail_out = static_cast<uInt>(inflated.size());
      const int ret = inflate(&zs, Z_NO_FLUSH);
      const std::size_t produced = inflated.size() - zs.avail_out;
      if (ret == Z_STREAM_END) {
        member_ended = true;
        ++members_done;
      } else if (ret != Z_OK && !(ret == Z_BUF_ERROR && zs.avail_in == 0)) {
        const char* why = zs.msg != nullptr ? zs.msg : zError(ret);
        if (members_done > 0 && !member_started && produced == 0) {
          end_source(fmt::format("unexpected data after the end of the gzip stream at compressed byte {} ({})",
                                 at, why));
        } else {
          end_source(fmt::format("gzip data corrupt near compressed byte {}: {}", compressed_pos(), why));
        }
      }
      if (produced > 0) {
        member_started = true;
        avail = inflated.data();
        avail_len = produced;
        return true;
      }
      if (source_ended) return false;
    }
  }

  // Copies up to n stream bytes to dst; fewer only at the end of the stream.
  std::size_t read(unsigned char* dst, std::size_t n) {
    std::size_t done_bytes = 0;
    while (done_bytes < n) {
      if (avail_len == 0) {
        if (source_ended) break;
        if (!(gzip ? fill_gzip() : fill_plain())) break;
      }
      const std::size_t k = std::min(n - done_bytes, avail_len);
      std::memcpy(dst + done_bytes, avail, k);
      avail += k;
      avail_len -= k;
      done_bytes += k;
    }
    pos += done_bytes;
    return done_bytes;
  }

  // "file ends after 12", or, when the source failed, why it ended.
  std::string ended_after(std::size_t got) const {
    if (source_error.empty()) return fmt::format("file ends after {}", got);
    return fmt::format("stream ends after {} ({})", got, source_error);
  }

  bool fail(std::uint64_t offset, std::string message) {
    problem = LogProblem{offset, std::move(message)};
    done = true;
    return false;
  }

  void open() {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(fmt::format("cannot open log file {}: {}", path, std::strerror(errno)));
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
      throw std::runtime_error(fmt::format("cannot read log file {}: it is a directory", path));
    }
    raw.resize(kBufferBytes);
    const std::size_t got = read_raw();
    gzip = got >= 2 && raw[0] == 0x1f && raw[1] == 0x8b;
    if (gzip) {
      inflated.resize(kBufferBytes);
      if (inflateInit2(&zs, 15 + 16) != Z_OK) {
        throw std::runtime_error(fmt::format("cannot read log file {}: zlib inflateInit2 failed", path));
      }
      zs_ready = true;
      zs.next_in = raw.data();
      zs.avail_in = static_cast<uInt>(got);
    } else {
      avail = raw.data();
      avail_len = got;
      if (got == 0) source_ended = true;
    }

    unsigned char header[kFileHeaderSize];
    const std::size_t n = read(header, sizeof header);
    if (n < sizeof header) {
      throw std::runtime_error(fmt::format(
          "{}: not an SSL log file: {} bytes{}, shorter than the {}-byte file header{}", path, n,
          gzip ? " after decompression" : "", kFileHeaderSize,
          source_error.empty() ? "" : " (" + source_error + ")"));
    }
    if (std::memcmp(header, kFileMagic.data(), kFileMagic.size()) != 0) {
      throw std::runtime_error(fmt::format("{}: not an SSL log file: starts with {}, expected \"{}\"", path,
                                           printable(header, kFileMagic.size()), kFileMagic));
    }
    version = static_cast<std::int32_t>(load_be32(header + kFileMagic.size()));
    if (version != kFileVersion) {
      throw std::runtime_error(
          fmt::format("{}: SSL log version {}, this reader reads version {}", path, version, kFileVersion));
    }
  }

  bool next(LogRecord& out) {
    if (done) return false;
    const std::uint64_t start = pos;
    unsigned char header[kRecordHeaderSize];
    const std::size_t got = read(header, sizeof header);
    if (got == 0) {
      if (source_error.empty()) {
        done = true;
        return false;
      }
      return fail(start, fmt::format("at byte {}: {}", start, source_error));
    }
    if (got < sizeof header) {
      return fail(start, fmt::format("record at byte {}: {}-byte record header expected, {}", start,
                                     kRecordHeaderSize, ended_after(got)));
    }
    const RecordHeader h = decode_record_header(header);
    if (h.size < 0) {
      return fail(start, fmt::format("record at byte {}: payload size {} is negative (type {}; corrupt record header?)",
                                     start, h.size, h.type));
    }
    if (h.size > kMaxPayloadSize) {
      return fail(start, fmt::format("record at byte {}: payload size {} exceeds the limit of {} bytes "
                                     "(type {}; corrupt record header?)",
                                     start, h.size, kMaxPayloadSize, h.type));
    }
    const auto size = static_cast<std::size_t>(h.size);
    std::size_t have = 0;
    out.payload.clear();
    while (have < size) {
      const std::size_t step = std::min(size - have, kPayloadStepBytes);
      out.payload.resize(have + step);
      const std::size_t n = read(reinterpret_cast<unsigned char*>(out.payload.data()) + have, step);
      have += n;
      if (n < step) {
        out.payload.resize(have);
        return fail(start, fmt::format("record at byte {}: payload of {} bytes announced, {}", start, size,
                                       ended_after(have)));
      }
    }
    out.receive_time_ns = h.receive_time_ns;
    out.type = h.type;
    out.offset = start;
    return true;
  }

  std::vector<std::uint64_t> read_index(std::string* why_not) const {
    auto none = [&](std::string why) {
      if (why_not != nullptr) *why_not = std::move(why);
      return std::vector<std::uint64_t>{};
    };
    if (gzip) return none("compressed");
    struct stat st {};
    if (::fstat(fd, &st) != 0) return none(fmt::format("cannot stat: {}", std::strerror(errno)));
    const auto size = static_cast<std::uint64_t>(st.st_size);
    constexpr std::uint64_t kTrailer = 8 + kIndexMagic.size();
    constexpr std::uint64_t kMinIndex = kRecordHeaderSize + kTrailer;
    if (size < kFileHeaderSize + kMinIndex) return none("no index");
    unsigned char trailer[kTrailer];
    if (!pread_all(fd, trailer, kTrailer, size - kTrailer)) return none("no index (cannot read the end of the file)");
    if (std::memcmp(trailer + 8, kIndexMagic.data(), kIndexMagic.size()) != 0) return none("no index");
    const std::uint64_t length = load_be64(trailer);
    if (length < kMinIndex || (length - kMinIndex) % 8 != 0 || length > size - kFileHeaderSize) {
      return none(fmt::format("index corrupt: it announces a length of {} bytes in a file of {}", length, size));
    }
    const std::uint64_t at = size - length;
    unsigned char header[kRecordHeaderSize];
    if (!pread_all(fd, header, kRecordHeaderSize, at)) return none("index corrupt: cannot read its header");
    const RecordHeader h = decode_record_header(header);
    if (h.type != static_cast<std::int32_t>(MessageType::kIndex2021) ||
        static_cast<std::uint64_t>(h.size) != length - kRecordHeaderSize) {
      return none(fmt::format("index corrupt: record at byte {} has type {} and size {}, expected type 6 and size {}",
                              at, h.type, h.size, length - kRecordHeaderSize));
    }
    const std::uint64_t count = (length - kMinIndex) / 8;
    std::vector<std::uint64_t> offsets;
    offsets.reserve(static_cast<std::size_t>(count));
    std::vector<unsigned char> chunk(std::min<std::uint64_t>(count * 8, kBufferBytes));
    std::uint64_t previous = 0;
    for (std::uint64_t i = 0; i < count;) {
      const std::uint64_t k = std::min<std::uint64_t>(count - i, chunk.size() / 8);
      if (!pread_all(fd, chunk.data(), k * 8, at + kRecordHeaderSize + i * 8)) {
        return none("index corrupt: cannot read its offsets");
      }
      for (std::uint64_t j = 0; j < k; ++j, ++i) {
        const std::uint64_t offset = load_be64(chunk.data() + j * 8);
        if (offset < kFileHeaderSize || offset + kRecordHeaderSize > at || (i > 0 && offset <= previous)) {
          return none(fmt::format("index corrupt: entry {} is byte {}, outside the records (bytes {}..{}) "
                                  "or not after the entry before",
                                  i, offset, kFileHeaderSize, at));
        }
        offsets.push_back(offset);
        previous = offset;
      }
    }
    if (why_not != nullptr) why_not->clear();
    return offsets;
  }
};

LogReader::LogReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->open();
}

LogReader::~LogReader() = default;

bool LogReader::next(LogRecord& out) { return impl_->next(out); }

const std::optional<LogProblem>& LogReader::problem() const { return impl_->problem; }

bool LogReader::compressed() const { return impl_->gzip; }

std::int32_t LogReader::version() const { return impl_->version; }

std::vector<std::uint64_t> LogReader::read_index() const { return impl_->read_index(nullptr); }

std::vector<std::uint64_t> LogReader::read_index(std::string* why_not) const { return impl_->read_index(why_not); }

std::uint64_t LogReader::position() const { return impl_->pos; }

}  // namespace vigil::log
