#include "vigil/ssl/eval/ground_truth.h"

#include "vigil/core/output_file.h"

#include "vigil/core/csv_line.h"

#include "vigil/core/units.h"

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace vigil {
namespace {


// Reads a CSV whose header must contain `columns`; calls row(values) with
// the cells in the order of `columns`.
template <typename Row>
void read_csv(const std::string& path, const std::vector<std::string>& columns, Row row) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty file, expected a header");
  const std::vector<std::string> header = split_csv_line(line);
  std::vector<std::size_t> idx;
  for (const std::string& c : columns) {
    const auto it = std::find(header.begin(), header.end(), c);
    if (it == header.end()) throw std::runtime_error(path + ": header lacks column '" + c + "'");
    idx.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  std::size_t line_no = 1;
  std::vector<std::string> cells(columns.size());
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const std::vector<std::string> all = split_csv_line(line);
    for (std::size_t k = 0; k < idx.size(); ++k) {
      if (idx[k] >= all.size())
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": missing column '" + columns[k] + "'");
      cells[k] = all[idx[k]];
    }
    row(cells, line_no);
  }
}

double number(const std::string& s, const std::string& path, std::size_t line) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v))
    throw std::runtime_error(path + ":" + std::to_string(line) + ": '" + s + "' is not a number");
  return v;
}

}  // namespace

long GroundTruth::ball_at(TimeS t, double tol) const {
  auto it = std::lower_bound(balls.begin(), balls.end(), t - tol, [](const BallTruth& b, double x) { return b.t_s < x; });
  if (it == balls.end() || it->t_s > t + tol) return -1;
  return static_cast<long>(it - balls.begin());
}

std::pair<std::size_t, std::size_t> GroundTruth::robots_at(TimeS t, double tol) const {
  auto lo = std::lower_bound(robots.begin(), robots.end(), t - tol, [](const RobotTruth& r, double x) { return r.t_s < x; });
  auto hi = std::upper_bound(lo, robots.end(), t + tol, [](double x, const RobotTruth& r) { return x < r.t_s; });
  return {static_cast<std::size_t>(lo - robots.begin()), static_cast<std::size_t>(hi - robots.begin())};
}

GroundTruth read_ground_truth(const std::string& ball_csv, const std::string& robots_csv) {
  GroundTruth g;
  read_csv(ball_csv, {"frame_number", "t_capture_s", "x_mm", "y_mm", "z_mm", "vx_mm_s", "vy_mm_s", "vz_mm_s"},
           [&](const std::vector<std::string>& c, std::size_t line) {
             BallTruth b;
             b.frame_number = static_cast<std::uint32_t>(number(c[0], ball_csv, line));
             b.t_s = number(c[1], ball_csv, line);
             b.p_m << mm_to_m(number(c[2], ball_csv, line)), mm_to_m(number(c[3], ball_csv, line)),
                 mm_to_m(number(c[4], ball_csv, line));
             b.v_m_s << mm_to_m(number(c[5], ball_csv, line)), mm_to_m(number(c[6], ball_csv, line)),
                 mm_to_m(number(c[7], ball_csv, line));
             g.balls.push_back(b);
           });
  if (!robots_csv.empty()) {
    read_csv(robots_csv, {"frame_number", "t_capture_s", "team", "id", "x_mm", "y_mm", "orientation_rad", "vx_mm_s", "vy_mm_s"},
             [&](const std::vector<std::string>& c, std::size_t line) {
               RobotTruth r;
               r.frame_number = static_cast<std::uint32_t>(number(c[0], robots_csv, line));
               r.t_s = number(c[1], robots_csv, line);
               if (c[2] == "yellow") r.team = Team::kYellow;
               else if (c[2] == "blue") r.team = Team::kBlue;
               else throw std::runtime_error(robots_csv + ":" + std::to_string(line) + ": team '" + c[2] + "' is neither yellow nor blue");
               r.id = static_cast<int>(number(c[3], robots_csv, line));
               r.p_m << mm_to_m(number(c[4], robots_csv, line)), mm_to_m(number(c[5], robots_csv, line));
               r.orientation_rad = number(c[6], robots_csv, line);
               r.v_m_s << mm_to_m(number(c[7], robots_csv, line)), mm_to_m(number(c[8], robots_csv, line));
               g.robots.push_back(r);
             });
  }
  auto by_t = [](const auto& a, const auto& b) { return a.t_s < b.t_s; };
  std::stable_sort(g.balls.begin(), g.balls.end(), by_t);
  std::stable_sort(g.robots.begin(), g.robots.end(), by_t);
  return g;
}

void write_ground_truth(const GroundTruth& truth, const std::string& ball_csv, const std::string& robots_csv) {
  // Each file appears whole or not at all (core/output_file.h).
  std::string text = "frame_number,t_capture_s,x_mm,y_mm,z_mm,vx_mm_s,vy_mm_s,vz_mm_s\n";
  char line[256];
  for (const BallTruth& t : truth.balls) {
    std::snprintf(line, sizeof line, "%u,%.6f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n", t.frame_number, t.t_s,
                  m_to_mm(t.p_m.x()), m_to_mm(t.p_m.y()), m_to_mm(t.p_m.z()), m_to_mm(t.v_m_s.x()),
                  m_to_mm(t.v_m_s.y()), m_to_mm(t.v_m_s.z()));
    text += line;
  }
  write_text_file(ball_csv, text);
  if (robots_csv.empty()) return;
  text = "frame_number,t_capture_s,team,id,x_mm,y_mm,orientation_rad,vx_mm_s,vy_mm_s\n";
  for (const RobotTruth& t : truth.robots) {
    std::snprintf(line, sizeof line, "%u,%.6f,%s,%d,%.3f,%.3f,%.5f,%.3f,%.3f\n", t.frame_number, t.t_s,
                  t.team == Team::kYellow ? "yellow" : "blue", t.id, m_to_mm(t.p_m.x()), m_to_mm(t.p_m.y()),
                  t.orientation_rad, m_to_mm(t.v_m_s.x()), m_to_mm(t.v_m_s.y()));
    text += line;
  }
  write_text_file(robots_csv, text);
}

}  // namespace vigil
