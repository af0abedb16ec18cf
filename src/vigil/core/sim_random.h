// Random numbers for the simulators that are the same on every platform and
// standard library (std::uniform_real_distribution and friends are not
// specified bit for bit, so the same seed could give another world
// elsewhere). SplitMix64 (Steele, Lea & Flood 2014): one 64-bit state, passes
// BigCrush, and any seed, 0 included, is fine.
#pragma once

#include <cstdint>

namespace vigil::sim {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t state_;
};

/// A well-mixed seed for stream `stream` of a run seeded with `seed`, so that
/// independent streams (one per camera and frame, say) never overlap and do
/// not depend on the order in which they are drawn.
inline std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream) {
  SplitMix64 a(seed ^ (0xD1B54A32D192ED03ull * (stream + 1)));
  a.next();
  return a.next();
}

}  // namespace vigil::sim
