// The standard SSL log file format (the one the SSL log recorders and
// players use), everything big-endian:
//   header  : 12 bytes "SSL_LOG_FILE", int32 version = 1
//   record  : int64 receive_time_ns, int32 type, int32 size, size bytes payload
//   index   : optional last record, timestamp 0, type 6, size 8N + 15:
//             N int64 record offsets, int64 this record's total length
//             (16-byte header included), then the 7 bytes "INDEXED".
// Whole files may be gzip'ed; readers detect that by the magic 0x1f 0x8b.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace vigil::log {

enum class MessageType : std::int32_t {
  kBlank = 0,          // skip
  kUnknown = 1,        // guess by parsing
  kVision2010 = 2,     // legacy SSL_WrapperPacket (2010 geometry)
  kRefbox2013 = 3,     // referee message
  kVision2014 = 4,     // SSL_WrapperPacket
  kTracker2020 = 5,    // TrackerWrapperPacket
  kIndex2021 = 6,      // index record
};

constexpr std::string_view kFileMagic = "SSL_LOG_FILE";
constexpr std::int32_t kFileVersion = 1;
constexpr std::size_t kFileHeaderSize = 16;
constexpr std::size_t kRecordHeaderSize = 16;
constexpr std::string_view kIndexMagic = "INDEXED";
constexpr int kNumMessageTypes = 7;

/// A payload larger than this is taken as corruption, not as a record.
constexpr std::int32_t kMaxPayloadSize = 64 * 1024 * 1024;

/// Human name of a message type ("SSL_VISION_2014"), "TYPE_OTHER" if unknown.
std::string_view message_type_name(std::int32_t type);

/// The 16 bytes in front of every payload, decoded.
struct RecordHeader {
  std::int64_t receive_time_ns = 0;
  std::int32_t type = 0;
  std::int32_t size = 0;  // payload bytes; negative only in a corrupt file
};

// Big-endian encoding, as everything in the file is. `bytes` holds at least
// 4 (resp. 8, kRecordHeaderSize) bytes.
inline void store_be32(std::uint32_t v, unsigned char* bytes) {
  for (int i = 3; i >= 0; --i, v >>= 8) bytes[i] = static_cast<unsigned char>(v & 0xffu);
}
inline void store_be64(std::uint64_t v, unsigned char* bytes) {
  for (int i = 7; i >= 0; --i, v >>= 8) bytes[i] = static_cast<unsigned char>(v & 0xffu);
}
inline std::uint32_t load_be32(const unsigned char* bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | bytes[i];
  return v;
}
inline std::uint64_t load_be64(const unsigned char* bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | bytes[i];
  return v;
}

inline void encode_record_header(const RecordHeader& h, unsigned char* bytes) {
  store_be64(static_cast<std::uint64_t>(h.receive_time_ns), bytes);
  store_be32(static_cast<std::uint32_t>(h.type), bytes + 8);
  store_be32(static_cast<std::uint32_t>(h.size), bytes + 12);
}
inline RecordHeader decode_record_header(const unsigned char* bytes) {
  return {static_cast<std::int64_t>(load_be64(bytes)), static_cast<std::int32_t>(load_be32(bytes + 8)),
          static_cast<std::int32_t>(load_be32(bytes + 12))};
}

/// Size of the index record payload for n record offsets: 8n + 15.
constexpr std::size_t index_payload_size(std::size_t n) { return 8 * n + 8 + kIndexMagic.size(); }

}  // namespace vigil::log
