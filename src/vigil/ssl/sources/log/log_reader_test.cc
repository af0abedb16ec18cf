#include "vigil/ssl/sources/log/log_reader.h"

#include "vigil/ssl/sources/log/log_samples.h"
#include "vigil/ssl/sources/log/log_writer.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>
#include <malloc.h>
#include <zlib.h>

#include <filesystem>
#include <stdexcept>

namespace vigil::log {
namespace {

using samples::file_bytes;
using samples::read_all;
using samples::Record;
using samples::write_file_bytes;

// Byte offset of every record when written in order after the file header.
std::vector<std::uint64_t> expected_offsets(const std::vector<Record>& records) {
  std::vector<std::uint64_t> offsets;
  std::uint64_t at = kFileHeaderSize;
  for (const auto& r : records) {
    offsets.push_back(at);
    at += kRecordHeaderSize + r.payload.size();
  }
  return offsets;
}

void expect_same_records(const std::vector<Record>& want, const std::vector<LogRecord>& got, std::size_t n) {
  ASSERT_GE(got.size(), n);
  const auto offsets = expected_offsets(want);
  for (std::size_t i = 0; i < n; ++i) {
    SCOPED_TRACE("record " + std::to_string(i));
    EXPECT_EQ(got[i].receive_time_ns, want[i].receive_time_ns);
    EXPECT_EQ(got[i].type, want[i].type);
    EXPECT_EQ(got[i].payload, want[i].payload);
    EXPECT_EQ(got[i].offset, offsets[i]);
  }
}

// A gzip stream of `bytes` (one member), made with zlib directly.
std::string gzip_bytes(std::string_view bytes) {
  z_stream zs{};
  EXPECT_EQ(deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&zs, bytes.size()) + 64, '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  zs.avail_in = static_cast<uInt>(bytes.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&zs, Z_FINISH), Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

TEST(LogReader, EveryMessageTypeRoundTrips) {
  const auto records = samples::every_type_records();
  const auto path = testing::temp_file("log_reader", "every.log");
  samples::write_records(path, records);
  LogReader reader(path);
  EXPECT_FALSE(reader.compressed());
  EXPECT_EQ(reader.version(), 1);
  std::vector<LogRecord> got;
  LogRecord r;
  while (reader.next(r)) got.push_back(r);
  EXPECT_FALSE(reader.problem()) << reader.problem()->message;
  ASSERT_EQ(got.size(), records.size());
  expect_same_records(records, got, records.size());
  EXPECT_FALSE(reader.next(r)) << "the end stays the end";
  EXPECT_EQ(reader.position(), std::filesystem::file_size(path));
}

TEST(LogReader, GzipIsDetectedByMagicNotByName) {
  const auto records = samples::every_type_records();
  const auto gz_named_log = testing::temp_file("log_reader", "gzip_without_suffix.log");
  const std::string bytes = samples::log_bytes(gz_named_log, records, {.write_index = false, .gzip = true});
  ASSERT_GE(bytes.size(), 2u);
  EXPECT_EQ(static_cast<unsigned char>(bytes[0]), 0x1f);
  EXPECT_EQ(static_cast<unsigned char>(bytes[1]), 0x8b);

  const auto plain_named_gz = testing::temp_file("log_reader", "plain_with_suffix.log.gz");
  samples::write_records(testing::temp_file("log_reader", "plain.log"), records);
  std::filesystem::copy_file(testing::temp_file("log_reader", "plain.log"), plain_named_gz,
                             std::filesystem::copy_options::overwrite_existing);

  for (const auto& [path, gzip] : {std::pair{gz_named_log, true}, std::pair{plain_named_gz, false}}) {
    SCOPED_TRACE(path);
    LogReader reader(path);
    EXPECT_EQ(reader.compressed(), gzip);
    const auto got = read_all(path);
    EXPECT_FALSE(got.problem);
    ASSERT_EQ(got.records.size(), records.size());
    expect_same_records(records, got.records, records.size());
  }
}

TEST(LogReader, ConcatenatedGzipMembersReadAsOneStream) {
  const auto records = samples::every_type_records();
  const auto plain = testing::temp_file("log_reader", "members.log");
  const std::string bytes = samples::log_bytes(plain, records);
  const std::size_t half = bytes.size() / 2;
  const auto path = testing::temp_file("log_reader", "members.log.gz");
  write_file_bytes(path, gzip_bytes(bytes.substr(0, half)) + gzip_bytes(bytes.substr(half)));
  const auto got = read_all(path);
  EXPECT_FALSE(got.problem) << got.problem->message;
  expect_same_records(records, got.records, records.size());
}

TEST(LogReader, TrailingGarbageAfterGzipIsAProblemAfterAllRecords) {
  const auto records = samples::every_type_records();
  const auto plain = testing::temp_file("log_reader", "garbage.log");
  const std::string bytes = samples::log_bytes(plain, records);
  const auto path = testing::temp_file("log_reader", "garbage.log.gz");
  write_file_bytes(path, gzip_bytes(bytes) + std::string(32, '\0'));
  const auto got = read_all(path);
  expect_same_records(records, got.records, records.size());
  ASSERT_TRUE(got.problem);
  EXPECT_EQ(got.problem->offset, bytes.size());
  EXPECT_NE(got.problem->message.find("after the end of the gzip stream"), std::string::npos) << got.problem->message;
}

TEST(LogReader, IndexIsReadBackAndDeliveredAsLastRecord) {
  const auto records = samples::every_type_records();
  const auto path = testing::temp_file("log_reader", "indexed.log");
  samples::write_records(path, records, {.write_index = true});
  LogReader reader(path);
  std::string why;
  EXPECT_EQ(reader.read_index(&why), expected_offsets(records));
  EXPECT_EQ(why, "");
  const auto got = read_all(path);
  EXPECT_FALSE(got.problem);
  ASSERT_EQ(got.records.size(), records.size() + 1);
  expect_same_records(records, got.records, records.size());
  const LogRecord& index = got.records.back();
  EXPECT_EQ(index.type, 6);
  EXPECT_EQ(index.receive_time_ns, 0);
  EXPECT_EQ(index.payload.size(), 8 * records.size() + 15);
  EXPECT_EQ(index.payload.substr(index.payload.size() - 7), "INDEXED");
}

TEST(LogReader, ReadIndexSaysWhyThereIsNone) {
  const auto records = samples::every_type_records();
  std::string why;
  const auto plain = testing::temp_file("log_reader", "no_index.log");
  samples::write_records(plain, records);
  EXPECT_TRUE(LogReader(plain).read_index(&why).empty());
  EXPECT_EQ(why, "no index");

  const auto gz = testing::temp_file("log_reader", "no_index.log.gz");
  samples::write_records(gz, records);
  EXPECT_TRUE(LogReader(gz).read_index(&why).empty());
  EXPECT_EQ(why, "compressed");

  // An index whose length field points before the file start.
  const auto indexed = testing::temp_file("log_reader", "bad_index.log");
  std::string bytes = samples::log_bytes(indexed, records, {.write_index = true});
  unsigned char* length = reinterpret_cast<unsigned char*>(bytes.data()) + bytes.size() - 15;
  store_be64(1u << 30, length);
  write_file_bytes(indexed, bytes);
  EXPECT_TRUE(LogReader(indexed).read_index(&why).empty());
  EXPECT_NE(why.find("index corrupt"), std::string::npos) << why;
}

TEST(LogReader, EmptyPayloadsAndHeaderOnlyFile) {
  const std::vector<Record> records = {{1, 0, ""}, {2, 4, ""}, {3, 3, "x"}, {4, 1, ""}};
  const auto path = testing::temp_file("log_reader", "empty_payloads.log");
  samples::write_records(path, records);
  const auto got = read_all(path);
  EXPECT_FALSE(got.problem);
  ASSERT_EQ(got.records.size(), records.size());
  expect_same_records(records, got.records, records.size());

  const auto header_only = testing::temp_file("log_reader", "header_only.log");
  samples::write_records(header_only, {});
  EXPECT_EQ(std::filesystem::file_size(header_only), kFileHeaderSize);
  const auto none = read_all(header_only);
  EXPECT_TRUE(none.records.empty());
  EXPECT_FALSE(none.problem);
}

TEST(LogReader, TypesOutsideTheKnownSetAreDelivered) {
  const std::vector<Record> records = {{1, 99, "abc"}, {2, -3, "de"}};
  const auto path = testing::temp_file("log_reader", "other_types.log");
  samples::write_records(path, records);
  const auto got = read_all(path);
  EXPECT_FALSE(got.problem);
  expect_same_records(records, got.records, records.size());
}

TEST(LogReader, RejectsFilesThatAreNotLogs) {
  auto expect_throw = [](const std::string& path, const std::string& needle) {
    try {
      LogReader reader(path);
      ADD_FAILURE() << "no exception for " << path;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_throw(testing::temp_file("log_reader", "does_not_exist.log"), "cannot open log file");
  const auto empty = testing::temp_file("log_reader", "empty.log");
  write_file_bytes(empty, "");
  expect_throw(empty, "0 bytes, shorter than the 16-byte file header");
  const auto text = testing::temp_file("log_reader", "text.log");
  write_file_bytes(text, "hello, this is not an SSL log\n");
  expect_throw(text, "not an SSL log file: starts with \"hello, this \"");
  const auto v2 = testing::temp_file("log_reader", "v2.log");
  write_file_bytes(v2, std::string("SSL_LOG_FILE\0\0\0\x02", 16));
  expect_throw(v2, "version 2");
  const auto bad_gzip = testing::temp_file("log_reader", "bad.gz");
  write_file_bytes(bad_gzip, std::string("\x1f\x8b\x08\x00garbage-garbage-garbage", 27));
  expect_throw(bad_gzip, "gzip");
  expect_throw(vigil::testing::temp_dir("log_reader").string(), "directory");
}

// Cutting a plain log at every byte: every record that ends before the cut
// is delivered; a cut inside a record is a problem at that record's offset
// saying how much was expected and how much there was.
TEST(LogReader, TruncationAtEveryByte) {
  std::mt19937 rng(3);
  const std::vector<Record> records = {
      {10, 4, samples::detection_packet(0, 1, 0.0, 1, 1, rng).SerializeAsString()},
      {11, 0, ""},
      {12, 5, samples::tracker_packet(1, 0.1).SerializeAsString()},
      {13, 3, "ref"},
  };
  const auto full_path = testing::temp_file("log_reader", "cut_full.log");
  const std::string bytes = samples::log_bytes(full_path, records);
  auto offsets = expected_offsets(records);
  offsets.push_back(bytes.size());  // the end of the last record
  const auto path = testing::temp_file("log_reader", "cut.log");
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    write_file_bytes(path, std::string_view(bytes).substr(0, cut));
    if (cut < kFileHeaderSize) {
      EXPECT_THROW(LogReader{path}, std::runtime_error);
      continue;
    }
    std::size_t complete = 0;
    while (offsets[complete + 1] <= cut) ++complete;
    const auto got = read_all(path);
    ASSERT_EQ(got.records.size(), complete);
    expect_same_records(records, got.records, complete);
    if (cut == offsets[complete]) {
      EXPECT_FALSE(got.problem) << "a cut between records is a shorter, valid log";
      continue;
    }
    ASSERT_TRUE(got.problem);
    const std::uint64_t at = offsets[complete];
    const std::uint64_t left = cut - at;
    EXPECT_EQ(got.problem->offset, at);
    const std::string want =
        left < kRecordHeaderSize
            ? "record at byte " + std::to_string(at) + ": 16-byte record header expected, file ends after " +
                  std::to_string(left)
            : "record at byte " + std::to_string(at) + ": payload of " +
                  std::to_string(records[complete].payload.size()) + " bytes announced, file ends after " +
                  std::to_string(left - kRecordHeaderSize);
    EXPECT_EQ(got.problem->message, want);
  }
}

// The same for a gzip'ed log: whatever decompresses is delivered intact,
// and a stream without its end is always reported.
TEST(LogReader, GzipTruncationAtEveryByte) {
  const auto records = samples::every_type_records();
  const auto full = testing::temp_file("log_reader", "gz_cut_full.log.gz");
  const std::string bytes = samples::log_bytes(full, records);
  const auto path = testing::temp_file("log_reader", "gz_cut.log");
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    write_file_bytes(path, std::string_view(bytes).substr(0, cut));
    samples::ReadResult got;
    try {
      got = read_all(path);
    } catch (const std::runtime_error&) {
      continue;  // too little left to hold the file header
    }
    expect_same_records(records, got.records, got.records.size());
    ASSERT_TRUE(got.problem);
    EXPECT_NE(got.problem->message.find("gzip stream cut short"), std::string::npos) << got.problem->message;
  }
}

// Flipping any byte of a gzip'ed log never crashes or hangs: the file is
// rejected, or a problem is reported, or the byte did not matter (gzip
// header fields such as the time stamp) and every record comes out intact.
TEST(LogReader, GzipCorruptionAtEveryByte) {
  const auto records = samples::every_type_records();
  const auto full = testing::temp_file("log_reader", "gz_flip_full.log.gz");
  const std::string bytes = samples::log_bytes(full, records);
  const auto path = testing::temp_file("log_reader", "gz_flip.log");
  int reported = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string flipped = bytes;
    flipped[i] = static_cast<char>(flipped[i] ^ 0x5a);
    write_file_bytes(path, flipped);
    samples::ReadResult got;
    try {
      got = read_all(path);
    } catch (const std::runtime_error&) {
      ++reported;
      continue;
    }
    if (got.problem) {
      ++reported;
      continue;
    }
    SCOPED_TRACE("flipped byte " + std::to_string(i));
    ASSERT_EQ(got.records.size(), records.size());
    expect_same_records(records, got.records, records.size());
  }
  EXPECT_GT(reported, static_cast<int>(bytes.size()) - 16) << "the CRC catches what inflate does not";
}

TEST(LogReader, CorruptSizesEndTheStreamAfterTheGoodRecords) {
  const std::vector<Record> good = {{1, 4, "abc"}, {2, 3, "defg"}};
  const auto base = testing::temp_file("log_reader", "sizes_base.log");
  const std::string bytes = samples::log_bytes(base, good);
  const std::uint64_t at = bytes.size();
  auto with_header = [&](std::int32_t size, std::string_view tail) {
    unsigned char h[kRecordHeaderSize];
    encode_record_header({3, 4, size}, h);
    return bytes + std::string(reinterpret_cast<char*>(h), sizeof h) + std::string(tail);
  };
  struct Case {
    std::int32_t size;
    std::string message;
  };
  const std::vector<Case> cases = {
      {-1, "record at byte 55: payload size -1 is negative (type 4; corrupt record header?)"},
      {kMaxPayloadSize + 1, "record at byte 55: payload size 67108865 exceeds the limit of 67108864 bytes "
                            "(type 4; corrupt record header?)"},
      {2'000'000'000, "record at byte 55: payload size 2000000000 exceeds the limit of 67108864 bytes "
                      "(type 4; corrupt record header?)"},
      {kMaxPayloadSize, "record at byte 55: payload of 67108864 bytes announced, file ends after 5"},
  };
  ASSERT_EQ(at, 55u);
  const auto path = testing::temp_file("log_reader", "sizes.log");
  for (const auto& c : cases) {
    SCOPED_TRACE(c.size);
    write_file_bytes(path, with_header(c.size, "12345"));
    const auto got = read_all(path);
    ASSERT_EQ(got.records.size(), good.size());
    expect_same_records(good, got.records, good.size());
    ASSERT_TRUE(got.problem);
    EXPECT_EQ(got.problem->offset, at);
    EXPECT_EQ(got.problem->message, c.message);
  }
}

// 50k records streamed: the heap in use stays flat, whatever the file size.
TEST(LogReader, BigLogStreamsWithBoundedMemory) {
  constexpr int kRecords = 50'000;
  std::mt19937 rng(5);
  const std::string payload = samples::detection_packet(1, 1, 0.5, 8, 2, rng).SerializeAsString();
  for (const bool gzip : {false, true}) {
    SCOPED_TRACE(gzip ? "gzip" : "plain");
    const auto path = testing::temp_file("log_reader", gzip ? "big.log.gz" : "big.log");
    {
      LogWriter w(path);
      for (int i = 0; i < kRecords; ++i) w.write(i, 4, payload);
    }
    LogReader reader(path);
    LogRecord r;
    const std::size_t heap_before = mallinfo2().uordblks;
    std::size_t heap_peak = heap_before;
    int n = 0;
    std::uint64_t bytes = 0;
    while (reader.next(r)) {
      ASSERT_EQ(r.receive_time_ns, n);
      bytes += r.payload.size();
      if (++n % 1000 == 0) heap_peak = std::max<std::size_t>(heap_peak, mallinfo2().uordblks);
    }
    EXPECT_FALSE(reader.problem());
    EXPECT_EQ(n, kRecords);
    EXPECT_EQ(bytes, std::uint64_t{kRecords} * payload.size());
    EXPECT_LT(heap_peak - heap_before, 64u * 1024) << "reading must not grow with the file ("
                                                    << bytes << " payload bytes read)";
    std::filesystem::remove(path);
  }
}

}  // namespace
}  // namespace vigil::log
