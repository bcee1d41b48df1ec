// Reproducible random numbers for the simulator.
//
// Contract: the same (seed, stream, index) always gives the same sequence on
// every platform: std::mt19937_64 is fully specified by the standard, and the
// uniform and Gaussian transforms are done here rather than by the
// implementation-defined std:: distributions.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace travd::sim {

class SimRandom {
 public:
  explicit SimRandom(std::uint64_t seed = 0) : engine_(seed) {}

  // An independent sequence per (seed, stream, index), e.g. stream = noise,
  // index = frame, so frames can be generated in any order.
  static SimRandom for_stream(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
    return SimRandom(mix(mix(mix(seed) ^ stream) ^ index));
  }

  // Uniform in [0, 1), 53 random bits.
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  // Standard normal (Box-Muller: each pair of uniforms gives two values).
  double gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform01();  // (0, 1]
    const double u2 = uniform01();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double angle = 2.0 * std::numbers::pi * u2;
    spare_ = r * std::sin(angle);
    has_spare_ = true;
    return r * std::cos(angle);
  }

 private:
  // splitmix64 finaliser: spreads nearby seeds far apart.
  static std::uint64_t mix(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  }
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace travd::sim
