// libFuzzer: log files (plain, gzip'ed, with or without an index), read
// whole as `vigil replay` and `vigil log` read them: every record to the
// first problem, which is reported, never a crash or an endless read.
#include "vigil/core/testing/fuzz_input.h"
#include "vigil/ssl/sources/log/log_reader.h"

#include <cstdint>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = vigil::testing::fuzz_file(data, size, ".log");
  try {
    vigil::log::LogReader reader(path);
    vigil::log::LogRecord record;
    while (reader.next(record)) {
    }
  } catch (const std::runtime_error&) {
    // "not an SSL log": a clear error is the right answer.
  }
  return 0;
}
