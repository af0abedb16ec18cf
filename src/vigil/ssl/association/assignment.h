// Gated assignment of observations to tracks: each observation to at most
// one track and each track to at most one observation, cheapest pairs
// first. With a handful of balls per frame, greedy on sorted costs equals
// the optimal assignment in practice and costs microseconds.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>

namespace vigil {

struct Pair {
  int observation = -1;
  int track = -1;
  double cost = std::numeric_limits<double>::infinity();
  bool kick = false;       // explained by a velocity jump, not by the prediction
  bool manoeuvre = false;  // by the prediction widened for a manoeuvre only
};

/// Fixed-capacity list of candidate pairs (no allocation on the hot path).
template <int Capacity>
class CandidatePairs {
 public:
  void clear() { n_ = 0; }
  /// Returns false (and drops the pair) when full.
  bool add(int observation, int track, double cost, bool kick = false, bool manoeuvre = false) {
    if (n_ >= Capacity) return false;
    pairs_[n_++] = Pair{observation, track, cost, kick, manoeuvre};
    return true;
  }
  /// Picks pairs cheapest first; calls take(pair) for each chosen one.
  template <typename Take>
  void assign_greedy(Take take) {
    std::sort(pairs_.begin(), pairs_.begin() + n_, [](const Pair& a, const Pair& b) { return a.cost < b.cost; });
    std::uint64_t obs_used = 0, track_used = 0;
    for (int i = 0; i < n_; ++i) {
      const Pair& p = pairs_[i];
      const std::uint64_t ob = 1ull << (p.observation & 63), tb = 1ull << (p.track & 63);
      if ((obs_used & ob) || (track_used & tb)) continue;
      obs_used |= ob;
      track_used |= tb;
      take(p);
    }
  }

 private:
  std::array<Pair, Capacity> pairs_{};
  int n_ = 0;
};

}  // namespace vigil
