// Seeded pseudo-random generator used for every random draw in gwrl (xoshiro256**,
// seeded through splitmix64). Distributions are our own so a seed gives the same stream
// with any standard library; `split` derives independent child streams for workers.
#pragma once

#include <cstdint>
#include <vector>

namespace gwrl {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0);

  uint64_t next_u64();
  // Uniform in [0, 1), 24 bits of mantissa.
  float uniform();
  // Uniform in [lo, hi).
  float uniform(float lo, float hi);
  double uniform_double();
  // Uniform integer in [lo, hi] (both inclusive), without modulo bias.
  int64_t randint(int64_t lo, int64_t hi);
  // Standard normal (Box-Muller, caches the second draw).
  float normal();
  float normal(float mean, float stddev) { return mean + stddev * normal(); }
  // A random permutation of 0..n-1 (Fisher-Yates).
  std::vector<int64_t> permutation(int64_t n);
  // A generator for child stream `stream`, independent of this one and of other streams.
  Rng split(uint64_t stream) const;

  uint64_t seed() const { return seed_; }

 private:
  uint64_t seed_;
  uint64_t s_[4];
  bool has_cached_normal_ = false;
  float cached_normal_ = 0.0f;
};

// Mixes a 64-bit value (splitmix64 finaliser); handy for hashing seeds with indices.
uint64_t mix_seed(uint64_t a, uint64_t b = 0);

}  // namespace gwrl
