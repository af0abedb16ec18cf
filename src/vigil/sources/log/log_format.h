// The standard SSL log file format (the one the SSL log recorders and
// players use), everything big-endian:
//   header  : 12 bytes "SSL_LOG_FILE", int32 version = 1
//   record  : int64 receive_time_ns, int32 type, int32 size, size bytes payload
//   index   : optional last record, timestamp 0, type 6, size 8N + 15:
//             N int64 record offsets, int64 this record's total length
//             (16-byte header included), then the 7 bytes "INDEXED".
// Whole files may be gzip'ed; readers detect that by the magic 0x1f 0x8b.
#pragma once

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

/// Human name of a message type ("SSL_VISION_2014"), "TYPE_<n>" if unknown.
std::string_view message_type_name(std::int32_t type);

}  // namespace vigil::log
