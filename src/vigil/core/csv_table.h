#pragma once
// A numeric CSV table read whole, columns found by header name: what the
// evaluation commands read (truth files, tracks, per-field points). Empty
// cells are NaN; a cell that is not a number is an error naming file, line
// and column.

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace vigil {

class CsvTable {
 public:
  /// Throws std::runtime_error when the file cannot be read, or a cell of a
  /// column in `required` is missing or not a number.
  static CsvTable read(const std::filesystem::path& path, const std::vector<std::string>& required);

  std::size_t rows() const { return rows_; }
  bool has(const std::string& column) const;
  /// The column's values; throws std::out_of_range naming the column.
  const std::vector<double>& column(const std::string& name) const;

 private:
  std::string path_;
  std::size_t rows_ = 0;
  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
};

}  // namespace vigil
