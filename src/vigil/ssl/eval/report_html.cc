#include "vigil/ssl/eval/report_html.h"

#include <fmt/format.h>

#include <cmath>
#include <initializer_list>
#include <numbers>

namespace vigil {
namespace {

using nlohmann::json;

// The value at a path of keys, or null when any part is missing: the page
// must render whatever an older or partial JSON holds.
const json& at(const json& j, std::initializer_list<const char*> path) {
  static const json null_value;
  const json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return null_value;
    p = &(*p)[k];
  }
  return *p;
}

std::string number(const json& v, double scale, int decimals, const char* suffix = "") {
  if (!v.is_number()) return "-";
  const double x = v.get<double>() * scale;
  if (!std::isfinite(x)) return "-";
  return fmt::format("{:.{}f}{}", x, decimals, suffix);
}

std::string count(const json& v) {
  if (v.is_number_integer()) return fmt::format("{}", v.get<long long>());
  return v.is_number() ? fmt::format("{}", v.get<double>()) : "-";
}

struct StatsRow {
  const char* label;
  const char* key;
  double scale;
  const char* unit;
};

std::string stats_table(const json& eval) {
  static const StatsRow rows[] = {
      {"ball position", "ball_position_m", 1e3, "mm"},
      {"ball position without placements", "ball_position_without_placements_m", 1e3, "mm"},
      {"raw ball detections (vision alone)", "raw_ball_position_m", 1e3, "mm"},
      {"ball velocity", "ball_velocity_m_s", 1e3, "mm/s"},
      {"robot position", "robot_position_m", 1e3, "mm"},
      {"robot velocity", "robot_velocity_m_s", 1e3, "mm/s"},
      {"robot orientation", "robot_orientation_rad", 180.0 / std::numbers::pi, "deg"},
  };
  std::string s = "<table>\n<tr><th>error</th><th>unit</th><th>RMSE</th><th>mean</th><th>median</th><th>p95</th>"
                  "<th>max</th><th>n</th></tr>\n";
  for (const StatsRow& r : rows) {
    const json& e = at(eval, {r.key});
    s += fmt::format("<tr><td>{}</td><td>{}</td>", html_escape(r.label), r.unit);
    for (const char* k : {"rmse", "mean", "median", "p95", "max"}) s += "<td>" + number(at(e, {k}), r.scale, 2) + "</td>";
    s += "<td>" + count(at(e, {"n"})) + "</td></tr>\n";
  }
  return s + "</table>\n";
}

std::string key_values(std::initializer_list<std::pair<std::string, std::string>> kv) {
  std::string s = "<table class=\"kv\">\n";
  for (const auto& [k, v] : kv) s += "<tr><th>" + html_escape(k) + "</th><td>" + html_escape(v) + "</td></tr>\n";
  return s + "</table>\n";
}

std::string eval_section(const json& e) {
  std::string s = "<h2>Scores against the truth</h2>\n";
  s += "<p>One evaluation per instant (the last output of each capture time); distances in the field plane.</p>\n";
  s += stats_table(e);
  s += "<h3>Primary ball</h3>\n";
  s += key_values({
      {"within 100 mm of the truth", number(at(e, {"primary_within_100mm_share"}), 100.0, 2, " %")},
      {"instants evaluated", count(at(e, {"instants"}))},
      {"instants without any ball", count(at(e, {"instants_no_ball"}))},
      {"placements (truth jumps > 0.3 m)", count(at(e, {"placements"}))},
      {"false-ball takeovers (primary > 0.5 m off)", count(at(e, {"takeovers"}))},
  });
  const json& c = at(e, {"ball_track_continuity"});
  s += "<h3>Track continuity</h3>\n<p>A break is a change of the primary ball's track id, or the ball vanishing "
       "from the output, between two instants whose true ball moved continuously.</p>\n";
  s += key_values({
      {"breaks per minute", number(at(c, {"breaks_per_minute"}), 1.0, 2)},
      {"breaks", count(at(c, {"breaks"}))},
      {"of them track id changes", count(at(c, {"id_changes"}))},
      {"of them dropouts", count(at(c, {"dropouts"}))},
      {"continuous truth covered", number(at(c, {"continuous_truth_s"}), 1.0, 1, " s")},
  });
  const json& q = at(e, {"reacquisition"});
  s += "<h3>Time to re-acquire</h3>\n<p>A loss begins when the primary ball is absent or more than 100 mm from "
       "the truth after having been within, and ends when it is within again.</p>\n";
  s += key_values({
      {"losses", count(at(q, {"losses"}))},
      {"of them beginning at a placement", count(at(q, {"at_placements"}))},
      {"not recovered by the end", count(at(q, {"unrecovered"}))},
      {"first within 100 mm after", number(at(q, {"first_within_s"}), 1e3, 0, " ms")},
  });
  s += "<table>\n<tr><th>losses</th><th>n</th><th>mean</th><th>median</th><th>p95</th><th>max</th></tr>\n";
  for (const auto& [label, key] : {std::pair{"every loss", "all_s"}, std::pair{"not at placements", "without_placements_s"}}) {
    const json& st = at(q, {key});
    if (!at(st, {"n"}).is_number() || at(st, {"n"}).get<double>() == 0) {
      s += fmt::format("<tr><td>{}</td><td>0</td><td>-</td><td>-</td><td>-</td><td>-</td></tr>\n", label);
      continue;
    }
    s += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n", label,
                     count(at(st, {"n"})), number(at(st, {"mean"}), 1e3, 0, " ms"),
                     number(at(st, {"median"}), 1e3, 0, " ms"), number(at(st, {"p95"}), 1e3, 0, " ms"),
                     number(at(st, {"max"}), 1e3, 0, " ms"));
  }
  s += "</table>\n";
  const json& id = at(e, {"robot_identity"});
  s += "<h3>Robot identities</h3>\n<p>Robots are named by team and id (their vision pattern). A switch is the "
       "estimate of (team, id) moving onto another true robot (within 90 mm of it, further from its own); a break "
       "is the estimate vanishing while the robot is still there.</p>\n";
  s += key_values({
      {"identity switches", count(at(id, {"switches"}))},
      {"samples on another robot", count(at(id, {"samples_on_other_robot"})) + " of " + count(at(id, {"samples"}))},
      {"track breaks", count(at(id, {"track_breaks"}))},
      {"breaks per robot-minute", number(at(id, {"breaks_per_robot_minute"}), 1.0, 3)},
      {"estimates of robots not in the truth", count(at(id, {"phantom_samples"}))},
      {"true robot samples without an estimate", count(at(e, {"robot_samples_missing"}))},
  });
  return s;
}

std::string figure(const ReportFigure& f) {
  return "<figure><img alt=\"" + html_escape(f.caption) + "\" src=\"data:image/png;base64," + base64(f.png) +
         "\"><figcaption>" + html_escape(f.caption) + "</figcaption></figure>\n";
}

std::string lost_frames_section(const ReportPage& page) {
  std::string s = "<h2>Lost-frame experiment</h2>\n";
  if (!page.lost_frames) return s + "<p>Not run.</p>\n";
  const json& lf = *page.lost_frames;
  s += fmt::format(
      "<p>The ball's detections are deleted from a share of the frames, chosen at random ({} runs per share, a "
      "new seed per run), and the primary ball is scored on the deleted frames: vigil against holding the last "
      "seen position, beside the causal oracle floor (the truth, continued from the last event seen: a "
      "tracker that only uses the past and foresees all but the kicks and touches it has not seen). {} frames, {} placements, {} frames not scored right "
      "after them; {:.1f} s.</p>\n",
      count(at(lf, {"runs"})), count(at(lf, {"frames"})), count(at(lf, {"placements"})),
      at(lf, {"frames"}).is_number() && at(lf, {"scored_frames"}).is_number()
          ? fmt::format("{}", at(lf, {"frames"}).get<long>() - at(lf, {"scored_frames"}).get<long>())
          : std::string("-"),
      at(lf, {"wall_s"}).is_number() ? at(lf, {"wall_s"}).get<double>() : 0.0);
  for (const ReportFigure& f : page.lost_frames_figures) s += figure(f);
  s += "<table>\n<tr><th>lost</th><th>deleted frames</th><th>vigil RMSE</th><th>hold-last RMSE</th><th>gain</th>"
       "<th>vigil mean</th><th>hold-last mean</th><th>vigil within 100 mm</th><th>hold-last within 100 mm</th>"
       "<th>floor RMSE</th><th>floor within 100 mm</th></tr>\n";
  const json& shares = at(lf, {"shares"});
  if (shares.is_array())
    for (const json& r : shares) {
      const json& v = at(r, {"vigil"});
      const json& h = at(r, {"hold_last"});
      const json& f = at(r, {"floor"});  // absent from older results: shown as "-"
      const json &vr = at(v, {"rmse_deleted_m"}), &hr = at(h, {"rmse_deleted_m"});
      std::string gain = "-";
      if (vr.is_number() && hr.is_number() && vr.get<double>() > 0)
        gain = fmt::format("{:.2f}x", hr.get<double>() / vr.get<double>());
      s += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
          "<td>{}</td><td>{}</td></tr>\n",
          number(at(r, {"share"}), 100.0, 0, " %"), count(at(r, {"deleted_frames"})), number(vr, 1e3, 1, " mm"),
          number(hr, 1e3, 1, " mm"), gain, number(at(v, {"mean_deleted_m"}), 1e3, 1, " mm"),
          number(at(h, {"mean_deleted_m"}), 1e3, 1, " mm"), number(at(v, {"within_100mm"}), 100.0, 1, " %"),
          number(at(h, {"within_100mm"}), 100.0, 1, " %"), number(at(f, {"rmse_deleted_m"}), 1e3, 1, " mm"),
          number(at(f, {"within_100mm"}), 100.0, 1, " %"));
    }
  s += "</table>\n<p>RMSE and mean: of the primary ball on the deleted frames, averaged over the runs. Within "
       "100 mm: share of all scored frames (a frame without any ball estimate counts as not within).</p>\n";
  return s;
}

constexpr const char* kStyle = R"(body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
h1{margin-bottom:0}.sub{color:#555;margin-top:.3em}
table{border-collapse:collapse;margin:.5em 0 1em}th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f3f3f3}td:first-child,table.kv th{text-align:left}
figure{margin:1em 0}img{max-width:100%}figcaption{color:#555;font-size:90%}
.notice{background:#fff3cd;border:1px solid #e0c36a;padding:.6em 1em}
pre{background:#f6f6f6;padding:.6em;overflow-x:auto;font-size:85%})";

}  // namespace

std::string base64(std::string_view in) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16 | static_cast<unsigned char>(in[i + 1]) << 8 |
                       static_cast<unsigned char>(in[i + 2]);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += kAlphabet[v >> 6 & 63];
    out += kAlphabet[v & 63];
  }
  if (i < in.size()) {
    const bool two = i + 1 < in.size();
    const unsigned v = static_cast<unsigned char>(in[i]) << 16 | (two ? static_cast<unsigned char>(in[i + 1]) << 8 : 0u);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += two ? kAlphabet[v >> 6 & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string render_report_html(const ReportPage& page) {
  std::string s = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" +
                  html_escape(page.title) + "</title>\n<style>\n" + kStyle + "\n</style>\n</head>\n<body>\n";
  s += "<h1>" + html_escape(page.title) + "</h1>\n<p class=\"sub\">" + html_escape(page.subtitle) + "</p>\n";
  for (const std::string& n : page.notices) s += "<p class=\"notice\">" + html_escape(n) + "</p>\n";
  s += eval_section(page.eval);
  s += "<h2>Tracks against the truth</h2>\n";
  if (page.track_figures.empty()) s += "<p>No pictures (see the notice above).</p>\n";
  for (const ReportFigure& f : page.track_figures) s += figure(f);
  s += lost_frames_section(page);
  if (!page.commands.empty()) {
    s += "<h2>How this was made</h2>\n<pre>";
    for (const std::string& c : page.commands) s += html_escape(c) + "\n";
    s += "</pre>\n";
  }
  return s + "</body>\n</html>\n";
}

}  // namespace vigil
