// The page `vigil report` writes: one self-contained HTML file (styles
// inline, images embedded as base64 data URIs) so that it can be mailed,
// attached to a CI run or opened offline and still show everything.
// The tables come from the JSON that `vigil eval --json` and
// `vigil experiment lost-frames --json` write; the figures are PNG bytes.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace vigil {

struct ReportFigure {
  std::string caption;
  std::string png;  // the file's bytes
};

struct ReportPage {
  std::string title;
  std::string subtitle;               // what was tracked (scenario, seed, duration)
  nlohmann::json eval;                // vigil eval --json
  std::optional<nlohmann::json> lost_frames;  // vigil experiment lost-frames --json
  std::vector<ReportFigure> lost_frames_figures, track_figures;
  /// Shown at the top, e.g. why there are no plots.
  std::vector<std::string> notices;
  /// The command lines that made the data, in order, to reproduce it.
  std::vector<std::string> commands;
};

std::string render_report_html(const ReportPage& page);

/// RFC 4648 base64 with padding.
std::string base64(std::string_view bytes);
/// Escapes & < > " ' for text and attribute values.
std::string html_escape(std::string_view text);

}  // namespace vigil
