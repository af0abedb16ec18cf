#include "vigil/stereo/sources/impacts_file.h"

#include "vigil/core/csv_line.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vigil {
namespace {


bool parse_double(const std::string& s, double* out) {
  if (s.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*out);
}

}  // namespace

ImpactsFile read_impacts_file(const std::filesystem::path& path) {
  ImpactsFile f;
  std::ifstream in(path);
  if (!in) {
    f.error = "cannot open impacts file " + path.string();
    return f;
  }
  std::string line;
  if (!std::getline(in, line)) {
    f.error = path.string() + ": empty file (expected a header starting with t_s)";
    return f;
  }
  const std::vector<std::string> header = split_csv_line(line);
  auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int t_col = column("t_s");
  if (t_col < 0) {
    f.error = path.string() + ": line 1: no t_s column in header '" + line + "'";
    return f;
  }
  const char* body_names[6] = {"x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s"};
  int body_cols[6];
  bool has_body = true;
  for (int i = 0; i < 6; ++i) {
    body_cols[i] = column(body_names[i]);
    has_body = has_body && body_cols[i] >= 0;
  }
  auto problem = [&](long line_no, const std::string& why) {
    ++f.bad_lines;
    if (f.problems.size() < 10) f.problems.push_back("line " + std::to_string(line_no) + ": " + why);
  };
  long line_no = 1;
  double last_t = -INFINITY;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> cells = split_csv_line(line);
    ImpactReport r;
    if (t_col >= static_cast<int>(cells.size()) || !parse_double(cells[t_col], &r.t_s)) {
      problem(line_no, "t_s is not a finite number in '" + line + "'");
      continue;
    }
    if (r.t_s < last_t) {
      problem(line_no, "time goes backwards (" + cells[t_col] + " after " + std::to_string(last_t) + ")");
      continue;
    }
    if (has_body) {
      double v[6];
      bool good = true;
      for (int i = 0; i < 6 && good; ++i)
        good = body_cols[i] < static_cast<int>(cells.size()) && parse_double(cells[body_cols[i]], &v[i]);
      if (!good) {
        problem(line_no, "striking body state is not six finite numbers in '" + line + "'");
        continue;
      }
      r.body = StrikingBody{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    }
    last_t = r.t_s;
    f.impacts.push_back(r);
  }
  return f;
}

}  // namespace vigil
