// slvnav SDK: portable random numbers for simulating plugins. The same seed gives the same bytes with every C++
// standard library, because neither std::normal_distribution nor std::uniform_real_distribution (whose algorithms
// the standard leaves open) is used. Generator: xoshiro256** (Blackman & Vigna), state filled by splitmix64.
// Normal variates: Marsaglia's polar method; the only libm call is std::log (std::sqrt is exact in IEEE 754).
//
// Streams: give each independent error source its own generator seeded with stream_seed(RunContext::seed, name)
// = seed XOR fnv1a64(name) (expanded by splitmix64), so switching one source on, off or rescaling it leaves every
// other source's numbers unchanged.
#pragma once

#include <cmath>
#include <cstdint>

namespace slvnav {

/// splitmix64 step (Steele, Lea & Flood): advances x and returns the next well-mixed 64-bit word.
inline std::uint64_t splitmix64(std::uint64_t& x) {
  x += 0x9E3779B97F4A7C15ull;
  std::uint64_t z = x;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// 64-bit FNV-1a hash of a NUL-terminated name; tags a stream so that its seed does not depend on stream order.
constexpr std::uint64_t fnv1a64(const char* name) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  for (; *name != '\0'; ++name) {
    h ^= static_cast<std::uint8_t>(*name);
    h *= 0x100000001B3ull;
  }
  return h;
}

/// The seed of the stream `name` within a run seeded with `run_seed`.
constexpr std::uint64_t stream_seed(std::uint64_t run_seed, const char* name) { return run_seed ^ fnv1a64(name); }

/// xoshiro256**: 256-bit state, period 2^256 - 1.
class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed = 0) { reseed(seed); }
  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& word : s_) word = splitmix64(x);  // splitmix64 never yields the all-zero state from 4 draws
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

/// Standard normal variates N(0, 1) by Marsaglia's polar method (pairs; the second of a pair is kept as a spare).
class NormalStream {
 public:
  explicit NormalStream(std::uint64_t seed = 0) : uniform_(seed) {}
  void reseed(std::uint64_t seed) {
    uniform_.reseed(seed);
    has_spare_ = false;
  }
  double next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform_.uniform01() - 1.0;
      v = 2.0 * uniform_.uniform01() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return u * m;
  }

 private:
  Xoshiro256 uniform_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace slvnav
