// Rng: the one random-number generator of the project (xoshiro256**, Blackman & Vigna 2018).
//
// Every stream (environment resets, exploration, replay sampling, evaluation, network init) is
// an `Rng` derived from the run's single `seed` with `Rng(seed, stream)`: SplitMix64 expands
// (seed, stream) into the 256-bit state, so streams are independent and reproducible. The
// distributions are written out here (not std::uniform_*_distribution, whose algorithms differ
// between standard libraries) so a seed gives the same numbers with any compiler. The state is
// four words and can be saved and restored exactly (checkpoints).
#pragma once

#include <array>
#include <cstdint>

namespace chdqn {

// Named stream ids: one per consumer of randomness, so adding a consumer never shifts another.
enum class Stream : std::uint64_t {
  kNetworkInit = 1,
  kEnvReset = 2,
  kExploration = 3,
  kReplay = 4,
  kEvalReset = 5,
  kEvalPoint = 6,  // fixed-step evaluation points: one substream per point
  kBasis = 7,      // a feature basis' own random draws (random_fourier's B, a learned basis' init)
};

class Rng {
 public:
  using State = std::array<std::uint64_t, 4>;

  explicit Rng(std::uint64_t seed, std::uint64_t stream = 0) {
    std::uint64_t x = seed ^ (0x9E3779B97F4A7C15ULL * (stream + 1));
    for (auto& w : s_) w = splitmix64(x);
  }
  Rng(std::uint64_t seed, Stream stream) : Rng(seed, static_cast<std::uint64_t>(stream)) {}

  // The index-th of a family of independent streams (e.g. one per evaluation point).
  static Rng substream(std::uint64_t seed, Stream stream, std::uint64_t index) {
    std::uint64_t x = index;
    return Rng(seed ^ splitmix64(x), stream);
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

  // Uniform double in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // low + (high - low) * U[0, 1): the formula numpy's Generator.uniform uses.
  double uniform(double low, double high) { return low + (high - low) * uniform01(); }

  // Unbiased integer in [0, n) (rejection sampling; n > 0).
  std::uint64_t uniform_int(std::uint64_t n) {
    const std::uint64_t threshold = (0 - n) % n;  // 2^64 mod n
    for (;;) {
      const std::uint64_t r = next();
      if (r >= threshold) return r % n;
    }
  }

  const State& state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  State s_{};
};

}  // namespace chdqn
