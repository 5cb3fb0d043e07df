// Portable pseudo-random numbers for the cross-light simulator: the same seed gives the same bytes on every
// platform and standard library (std::uniform_real_distribution is not specified bit-exactly, so it is not used).
// xoshiro256** (Blackman & Vigna) seeded through splitmix64; doubles from the top 53 bits.
#pragma once

#include <cstdint>

namespace slvnav::cross_light {

/// splitmix64 step: used to expand one 64-bit seed into the generator state.
inline std::uint64_t splitmix64(std::uint64_t& x) {
  x += 0x9E3779B97F4A7C15ull;
  std::uint64_t z = x;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// xoshiro256**. Called by the simulator once per frame for the jitter and the pixel noise.
class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }
  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& word : s_) word = splitmix64(x);
  }
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  /// Uniform in [0, 1): the top 53 bits times 2^-53, exact in double.
  double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [-a, a).
  double uniform_symmetric(double a) { return a * (2.0 * uniform01() - 1.0); }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace slvnav::cross_light
