// Writing a file so that a failed or interrupted run never leaves a
// truncated file where a good one was: the bytes go to a temporary file
// beside the target (same folder, so the rename cannot cross file
// systems), renamed over the target only when the writer is done. A writer
// destroyed while an exception unwinds, or never committed, removes its
// temporary and leaves the target as it was.
//
// And a command must never write over its own input (`vigil replay a.log
// --out a.log` would truncate the log it is reading): refuse_to_overwrite
// compares the files themselves, so a second name for the same file (a
// link, another path) is caught too.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace vigil {

class OutputFile {
 public:
  /// Reserves a temporary name beside path (nothing is created yet).
  explicit OutputFile(std::string path);
  /// Commits when destroyed normally, discards when an exception unwinds.
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::string& path() const { return path_; }
  /// Where to write the bytes.
  const std::string& temp_path() const { return temp_; }
  /// Renames the temporary over the target. Throws std::runtime_error
  /// naming both when that fails. Idempotent.
  void commit();
  /// Removes the temporary; the target keeps what it had.
  void discard() noexcept;

 private:
  std::string path_, temp_;
  int uncaught_at_start_;
  bool done_ = false;
};

/// Writes text to path through an OutputFile: the whole text or, on any
/// failure, nothing and the old file kept. Throws std::runtime_error naming
/// the path and the reason.
void write_text_file(const std::string& path, std::string_view text);

/// Throws std::invalid_argument ("refusing to write OUT: it is the input
/// IN") when an output is the same file as an input. Empty names and files
/// that do not exist yet are skipped.
void refuse_to_overwrite(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs);

}  // namespace vigil
