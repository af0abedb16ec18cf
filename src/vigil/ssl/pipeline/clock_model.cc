#include "vigil/ssl/pipeline/clock_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vigil {

ClockLine fit_lower_envelope(std::span<const ClockPoint> points, const ClockModelOptions& options,
                             std::vector<ClockPoint>& hull) {
  ClockLine line;
  line.reference_s = points.back().receive_s;
  auto lowest_with_slope = [&](double slope) {
    double a = std::numeric_limits<double>::infinity();
    for (const ClockPoint& p : points) a = std::min(a, p.offset_s - slope * (p.receive_s - line.reference_s));
    return a;
  };
  const double span = points.back().receive_s - points.front().receive_s;
  if (points.size() < 3 || span < options.min_span_s) {
    line.offset_s = lowest_with_slope(0.0);
    return line;
  }
  // The lower convex hull, left to right.
  hull.clear();
  auto cross = [](const ClockPoint& a, const ClockPoint& b, const ClockPoint& c) {
    return (b.receive_s - a.receive_s) * (c.offset_s - a.offset_s) -
           (b.offset_s - a.offset_s) * (c.receive_s - a.receive_s);
  };
  double mean_r = 0.0;
  for (const ClockPoint& p : points) {
    mean_r += p.receive_s;
    while (hull.size() >= 2 && cross(hull[hull.size() - 2], hull.back(), p) <= 0.0) hull.pop_back();
    hull.push_back(p);
  }
  mean_r /= static_cast<double>(points.size());
  // sum(offset_i - line(r_i)) = n (mean offset - line(mean r)): the best
  // line is the highest one at the mean receive time, the hull's edge there.
  std::size_t k = 0;
  while (k + 2 < hull.size() && hull[k + 1].receive_s < mean_r) ++k;
  const ClockPoint& a = hull[k];
  const ClockPoint& b = hull[k + 1];
  const double slope = (b.offset_s - a.offset_s) / (b.receive_s - a.receive_s);
  if (!(std::abs(slope) <= options.max_drift)) {
    line.drift = std::clamp(std::isfinite(slope) ? slope : 0.0, -options.max_drift, options.max_drift);
    line.offset_s = lowest_with_slope(line.drift);
    return line;
  }
  line.drift = slope;
  line.offset_s = a.offset_s + slope * (line.reference_s - a.receive_s);
  return line;
}

bool ClockModel::observe(double receive_s, double capture_s) {
  if (!std::isfinite(receive_s) || !std::isfinite(capture_s)) {
    ++rejected_;
    return false;
  }
  const ClockPoint p{receive_s, receive_s - capture_s};
  if (ready()) {
    const double off = p.offset_s - offset_at(receive_s);
    const bool receive_went_back = receive_s < buckets_.back().receive_s - options_.step_s;
    if (off < -options_.step_s || receive_went_back) {
      // Received before it was captured, by the model: impossible but for a
      // step (or a stray). Held aside until enough agree.
      late_run_ = false;
      const bool agrees = !candidates_.empty() &&
                          std::abs(p.offset_s - candidates_.back().offset_s) <= options_.step_s &&
                          receive_s >= candidates_.back().receive_s - options_.step_s;
      if (!agrees) candidates_.clear();
      candidates_.push_back(p);
      if (candidates_.size() < options_.step_confirm_points) {
        ++set_aside_;
        return true;
      }
      set_aside_ -= candidates_.size() - 1;  // they were a step after all
      const std::vector<ClockPoint> from = std::move(candidates_);
      candidates_.clear();
      restart();
      ++steps_;
      for (const ClockPoint& c : from) add(c);
      return true;
    }
    candidates_.clear();
    if (off > options_.step_s) {
      // Late, which latency can be; a step only when every point is.
      if (!late_run_) {
        late_run_ = true;
        late_since_s_ = receive_s;
      } else if (receive_s - late_since_s_ >= options_.step_confirm_s) {
        std::vector<ClockPoint> from;
        for (const ClockPoint& q : recent_)
          if (q.receive_s >= late_since_s_) from.push_back(q);
        from.push_back(p);
        points_ -= from.size() - 1;  // counted when they came; counted again below
        late_run_ = false;
        restart();
        ++steps_;
        for (const ClockPoint& c : from) add(c);
        return true;
      }
    } else {
      late_run_ = false;
    }
  }
  add(p);
  return true;
}

void ClockModel::add(const ClockPoint& p) {
  ++points_;
  const auto bucket = [this](double r) { return std::floor(r / options_.bucket_s); };
  if (!buckets_.empty() && bucket(buckets_.back().receive_s) == bucket(p.receive_s)) {
    if (p.offset_s < buckets_.back().offset_s) buckets_.back() = p;
  } else {
    buckets_.push_back(p);
  }
  const auto old = std::find_if(buckets_.begin(), buckets_.end() - 1, [&](const ClockPoint& q) {
    return q.receive_s >= p.receive_s - options_.horizon_s;
  });
  buckets_.erase(buckets_.begin(), old);
  recent_.push_back(p);
  const double keep_s = std::max(options_.latency_window_s, options_.shift_confirm_s) + 0.1;
  while (recent_.front().receive_s < p.receive_s - keep_s) recent_.pop_front();
  line_ = fit_lower_envelope(buckets_, options_, hull_);
  follow_a_rise(p.receive_s);
}

void ClockModel::restart() {
  buckets_.clear();
  recent_.clear();
  line_ = {};
}

void ClockModel::follow_a_rise(double receive_s) {
  const double since = receive_s - options_.shift_confirm_s;
  if (recent_.front().receive_s > since || buckets_.front().receive_s >= since) return;  // too little seen
  double lowest = std::numeric_limits<double>::infinity();
  for (auto it = recent_.rbegin(); it != recent_.rend() && it->receive_s >= since; ++it)
    lowest = std::min(lowest, it->offset_s - offset_at(it->receive_s));
  if (!(lowest > options_.shift_s)) return;
  for (ClockPoint& p : buckets_)
    if (p.receive_s < since) p.offset_s += lowest;
  line_ = fit_lower_envelope(buckets_, options_, hull_);
  ++shifts_;
}


ClockStatus ClockModel::status() const {
  ClockStatus s;
  s.ready = ready();
  s.points = points_;
  s.rejected = rejected_;
  s.steps = steps_;
  s.shifts = shifts_;
  s.set_aside = set_aside_;
  if (!s.ready) return s;
  s.offset_s = offset_at(buckets_.back().receive_s);
  s.drift = line_.drift;
  s.span_s = buckets_.back().receive_s - buckets_.front().receive_s;
  std::vector<double> above;
  above.reserve(recent_.size());
  const double since = buckets_.back().receive_s - options_.latency_window_s;
  for (const ClockPoint& p : recent_)
    if (p.receive_s >= since) above.push_back(std::max(0.0, p.offset_s - offset_at(p.receive_s)));
  if (!above.empty()) {
    auto mid = above.begin() + static_cast<std::ptrdiff_t>(above.size() / 2);
    std::nth_element(above.begin(), mid, above.end());
    s.latency_s = *mid;
  }
  return s;
}

}  // namespace vigil
