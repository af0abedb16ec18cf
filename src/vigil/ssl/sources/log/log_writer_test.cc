#include "vigil/ssl/sources/log/log_writer.h"

#include "vigil/ssl/sources/log/log_reader.h"
#include "vigil/ssl/sources/log/log_samples.h"
#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

namespace vigil::log {
namespace {

using samples::file_bytes;
using samples::read_all;

std::string bytes_of(std::initializer_list<int> values) {
  std::string s;
  for (const int v : values) s += static_cast<char>(v);
  return s;
}

// The exact bytes, derived by hand from the format: big-endian everywhere.
TEST(LogWriter, WritesTheFormatByteForByte) {
  const auto path = testing::temp_file("log_writer", "bytes.log");
  {
    LogWriter w(path);
    w.write(0x0102030405060708, MessageType::kVision2014, "ab");
  }
  const std::string want = std::string("SSL_LOG_FILE") + bytes_of({0, 0, 0, 1}) +
                           bytes_of({1, 2, 3, 4, 5, 6, 7, 8}) + bytes_of({0, 0, 0, 4}) + bytes_of({0, 0, 0, 2}) + "ab";
  EXPECT_EQ(file_bytes(path), want);
}

TEST(LogWriter, IndexLayout) {
  const auto path = testing::temp_file("log_writer", "index_bytes.log");
  {
    LogWriter w(path, {.write_index = true});
    w.write(1, 3, "x");    // at byte 16, 17 bytes long
    w.write(2, 4, "yz");   // at byte 33, 18 bytes long
    EXPECT_EQ(w.records_written(), 2u);
  }
  // Index at byte 51: header (t 0, type 6, size 2*8 + 15 = 31), offsets 16
  // and 33, total length 16 + 31 = 47, "INDEXED".
  const std::string index = bytes_of({0, 0, 0, 0, 0, 0, 0, 0}) + bytes_of({0, 0, 0, 6}) + bytes_of({0, 0, 0, 31}) +
                            bytes_of({0, 0, 0, 0, 0, 0, 0, 16}) + bytes_of({0, 0, 0, 0, 0, 0, 0, 33}) +
                            bytes_of({0, 0, 0, 0, 0, 0, 0, 47}) + "INDEXED";
  const std::string bytes = file_bytes(path);
  ASSERT_EQ(bytes.size(), 51u + 47u);
  EXPECT_EQ(bytes.substr(51), index);
  EXPECT_EQ(LogReader(path).read_index(), (std::vector<std::uint64_t>{16, 33}));
}

TEST(LogWriter, EmptyIndex) {
  const auto path = testing::temp_file("log_writer", "empty_index.log");
  LogWriter(path, {.write_index = true}).close();
  std::string why;
  EXPECT_TRUE(LogReader(path).read_index(&why).empty());
  EXPECT_EQ(why, "");
  EXPECT_EQ(std::filesystem::file_size(path), kFileHeaderSize + kRecordHeaderSize + 15);
}

// What a killed recorder (a writer that is not atomic) leaves behind:
// everything up to the last flush reads back. A gzip stream without its end
// is reported as cut short.
TEST(LogWriter, FlushMakesRecordsReadableBeforeClose) {
  for (const bool gzip : {false, true}) {
    SCOPED_TRACE(gzip ? "gzip" : "plain");
    const auto path = testing::temp_file("log_writer", gzip ? "flush.log.gz" : "flush.log");
    LogWriter w(path, {.atomic = false});
    for (int i = 0; i < 10; ++i) w.write(i, 4, std::string(100, static_cast<char>('a' + i)));
    w.flush();
    const auto got = read_all(path);
    ASSERT_EQ(got.records.size(), 10u);
    EXPECT_EQ(got.records[9].payload, std::string(100, 'j'));
    EXPECT_EQ(got.problem.has_value(), gzip);
    if (gzip) {
      EXPECT_NE(got.problem->message.find("gzip stream cut short"), std::string::npos);
    }
    w.close();
    const auto closed = read_all(path);
    EXPECT_EQ(closed.records.size(), 10u);
    EXPECT_FALSE(closed.problem);
  }
}

// By default a log appears at its path only when closed: a run that fails
// half-way (an exception unwinds through the writer) leaves the good file
// that was there, and no temporary beside it.
TEST(LogWriter, AFailedRunKeepsTheOldLog) {
  const auto dir = testing::temp_dir("log_writer_atomic");
  const std::string path = (dir / "out.log").string();
  samples::write_records(path, samples::every_type_records());
  const auto good = read_all(path);
  ASSERT_FALSE(good.records.empty());
  try {
    LogWriter w(path);
    w.write(1, 4, "the start of another log");
    EXPECT_EQ(read_all(path).records.size(), good.records.size()) << "the old log is whole while writing";
    throw std::runtime_error("the run failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(read_all(path).records.size(), good.records.size());
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir), std::filesystem::directory_iterator()), 1);
  {
    LogWriter w(path);
    w.write(1, 4, "a whole new log");
  }
  const auto replaced = read_all(path);
  ASSERT_EQ(replaced.records.size(), 1u);
  EXPECT_EQ(replaced.records[0].payload, "a whole new log");
}

TEST(LogWriter, GzipBySuffixOrOption) {
  const auto by_suffix = testing::temp_file("log_writer", "by_suffix.log.gz");
  const auto by_option = testing::temp_file("log_writer", "by_option.log");
  const auto plain = testing::temp_file("log_writer", "plain.log");
  samples::write_records(by_suffix, samples::every_type_records());
  samples::write_records(by_option, samples::every_type_records(), {.gzip = true});
  samples::write_records(plain, samples::every_type_records());
  EXPECT_TRUE(LogReader(by_suffix).compressed());
  EXPECT_TRUE(LogReader(by_option).compressed());
  EXPECT_FALSE(LogReader(plain).compressed());
  EXPECT_LT(std::filesystem::file_size(by_suffix), std::filesystem::file_size(plain));
}

TEST(LogWriter, MisuseIsRefused) {
  EXPECT_THROW(LogWriter(testing::temp_file("log_writer", "x.log.gz"), {.write_index = true}), std::invalid_argument);
  try {
    LogWriter w("/nonexistent-dir/x.log");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.log"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
  LogWriter w(testing::temp_file("log_writer", "closed.log"));
  EXPECT_THROW(w.write(0, 4, std::string(static_cast<std::size_t>(kMaxPayloadSize) + 1, 'x')), std::invalid_argument);
  w.close();
  w.close();  // idempotent
  EXPECT_THROW(w.write(0, 4, "late"), std::logic_error);
  EXPECT_EQ(w.records_written(), 0u);
}

}  // namespace
}  // namespace vigil::log
