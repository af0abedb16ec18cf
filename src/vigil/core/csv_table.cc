#include "vigil/core/csv_table.h"

#include "vigil/core/csv_line.h"

#include <cerrno>
#include <cstring>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vigil {
CsvTable CsvTable::read(const std::filesystem::path& path, const std::vector<std::string>& required) {
  CsvTable t;
  t.path_ = path.string();
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + t.path_ + ": " + std::strerror(errno));
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(t.path_ + ": empty file, expected a header");
  t.names_ = split_csv_line(line);
  for (const std::string& r : required)
    if (!t.has(r)) throw std::runtime_error(t.path_ + ": line 1: no column '" + r + "'");
  t.columns_.assign(t.names_.size(), {});
  std::vector<bool> needed(t.names_.size(), false);
  for (std::size_t i = 0; i < t.names_.size(); ++i)
    for (const std::string& r : required) needed[i] = needed[i] || t.names_[i] == r;
  long line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split_csv_line(line);
    for (std::size_t i = 0; i < t.names_.size(); ++i) {
      double v = NAN;
      if (i < cells.size() && !cells[i].empty()) {
        char* end = nullptr;
        v = std::strtod(cells[i].c_str(), &end);
        if (end != cells[i].c_str() + cells[i].size()) v = NAN;
      }
      if (needed[i] && std::isnan(v))
        throw std::runtime_error(t.path_ + ": line " + std::to_string(line_no) + ": column '" + t.names_[i] +
                                 "' is not a number");
      t.columns_[i].push_back(v);
    }
    ++t.rows_;
  }
  return t;
}

bool CsvTable::has(const std::string& column) const {
  for (const std::string& n : names_)
    if (n == column) return true;
  return false;
}

const std::vector<double>& CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < names_.size(); ++i)
    if (names_[i] == name) return columns_[i];
  throw std::out_of_range(path_ + ": no column '" + name + "'");
}

}  // namespace vigil
