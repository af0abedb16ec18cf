#pragma once
// One line of a CSV file split into cells: every file vigil reads (truth,
// tracks, impacts) is plain comma-separated numbers with a header, written by
// vigil, a simulator or a spreadsheet. Spaces around a cell and a Windows
// line end are dropped; a trailing comma gives a last, empty cell.

#include <string>
#include <string_view>
#include <vector>

namespace vigil {

inline std::vector<std::string> split_csv_line(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view cell = line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    while (!cell.empty() && cell.front() == ' ') cell.remove_prefix(1);
    while (!cell.empty() && cell.back() == ' ') cell.remove_suffix(1);
    cells.emplace_back(cell);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

}  // namespace vigil
