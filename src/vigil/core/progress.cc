#include "vigil/core/progress.h"

#include <fmt/format.h>

#include <algorithm>

#include <unistd.h>

namespace vigil {

ProgressMeter::Style ProgressMeter::style_for_stderr(bool quiet) {
  if (quiet) return Style::kOff;
  return ::isatty(STDERR_FILENO) ? Style::kBar : Style::kLines;
}

ProgressMeter::ProgressMeter(std::string label, std::string unit, std::ostream& out, Style style)
    : label_(std::move(label)), unit_(std::move(unit)), out_(out), style_(style),
      t0_(std::chrono::steady_clock::now()), last_draw_(t0_) {}

std::string ProgressMeter::text(std::size_t done, std::size_t total, double elapsed_s) const {
  const double f = total ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
  std::string eta;
  // An estimate from the first few percent is mostly noise; wait for 2 %.
  if (done < total && f >= 0.02) eta = fmt::format(", about {:.0f} s left", elapsed_s * (1.0 - f) / f);
  return fmt::format("{:3d} % ({}/{} {}, {:.1f} s{})", static_cast<int>(100 * f), done, total, unit_, elapsed_s, eta);
}

void ProgressMeter::update(std::size_t done, std::size_t total) {
  if (style_ == Style::kOff || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - t0_).count();
  const bool last = done >= total;
  if (style_ == Style::kBar) {
    // Redrawing more often than 10 times a second only costs time.
    if (!last && drawn_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
    const double f = total ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
    constexpr std::size_t kWidth = 30;
    const auto filled = std::min(kWidth, static_cast<std::size_t>(f * kWidth));
    // Trailing spaces wipe what a longer previous line left behind.
    out_ << "\r" << label_ << " [" << std::string(filled, '#') << std::string(kWidth - filled, '.') << "] "
         << text(done, total, elapsed) << "    " << (last ? "\n" : "") << std::flush;
    last_draw_ = now;
    drawn_ = true;
  } else {
    const int tenth = total ? static_cast<int>(10 * done / total) : 10;
    if (tenth <= last_tenth_) return;
    last_tenth_ = tenth;
    out_ << label_ << ": " << text(done, total, elapsed) << "\n" << std::flush;
  }
  finished_ = last;
}

}  // namespace vigil
