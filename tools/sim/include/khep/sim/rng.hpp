// Seeded pseudo-random numbers for the simulator. Every random quantity in
// khep-sim comes from one of these, so a run is a pure function of --seed.
//
// Generator: xoshiro256** (Blackman and Vigna, "Scrambled linear
// pseudorandom number generators", 2018), seeded through SplitMix64 as its
// authors recommend. Normal deviates use the Box-Muller transform with
// both outputs consumed in order. std::normal_distribution is not used
// because its algorithm differs between standard libraries.
#pragma once

#include <cstdint>

namespace khep::sim {

// SplitMix64 step: advances *state and returns the next output.
uint64_t SplitMix64(uint64_t* state);

// Derive an independent stream seed from a master seed and a stream tag, so
// that (for example) adding a lamp does not change the wheel-slip noise.
uint64_t StreamSeed(uint64_t master_seed, uint64_t stream_tag);

class Rng {
 public:
  explicit Rng(uint64_t seed = 1);

  uint64_t NextU64();
  // Uniform in [0, 1), 53 random bits.
  double Uniform();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Standard normal deviate (mean 0, standard deviation 1).
  double Normal();

 private:
  uint64_t s_[4];
  bool have_spare_ = false;
  double spare_ = 0;
};

}  // namespace khep::sim
