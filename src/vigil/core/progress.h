// Progress of long runs (experiments, reports), written to a stream that is
// usually stderr. On a terminal a bar is redrawn in place; anywhere else (a
// CI log, a file) a bar would leave hundreds of carriage returns, so one
// plain line is written per tenth of the work instead.
#pragma once

#include <chrono>
#include <cstddef>
#include <ostream>
#include <string>

namespace vigil {

class ProgressMeter {
 public:
  enum class Style { kOff, kBar, kLines };

  /// kOff when quiet, kBar when stderr is a terminal, kLines otherwise.
  static Style style_for_stderr(bool quiet);

  /// label names the job ("lost frames passes"), unit what is counted ("runs").
  ProgressMeter(std::string label, std::string unit, std::ostream& out, Style style);

  /// done of total finished. Not thread-safe: callers serialise.
  void update(std::size_t done, std::size_t total);

 private:
  std::string text(std::size_t done, std::size_t total, double elapsed_s) const;

  std::string label_, unit_;
  std::ostream& out_;
  Style style_;
  std::chrono::steady_clock::time_point t0_, last_draw_;
  int last_tenth_ = 0;
  bool drawn_ = false, finished_ = false;
};

}  // namespace vigil
