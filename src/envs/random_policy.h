// The uniformly random policy's return, the chance level the paper subtracts from every
// reported return ("normalised return", docs/design.md section 7).
#pragma once

#include <cstdint>

#include "envs/env.h"

namespace gwrl::envs {

// The reset seed of evaluation episode k under `seed`; evaluations that compare against
// the random policy use the same episodes.
uint64_t episode_seed(uint64_t seed, int64_t episode);

// Draws a uniform action: an index in 0..n-1 for discrete spaces (written as a float),
// otherwise each dimension uniform in [low, high]. `out` has 1 or n values.
void sample_uniform_action(const ActionSpace& space, Rng& rng, float* out);

struct ReturnStats {
  int64_t episodes = 0;
  double mean_return = 0, std_return = 0;
  double mean_length = 0;
  double terminated_fraction = 0;  // episodes that ended by termination, not the time limit
};

// Runs `episodes` episodes of a uniformly random policy (episode k reset with
// episode_seed(seed, k), actions from their own stream) without rendering.
ReturnStats random_policy_return(const Env& prototype, int64_t episodes, uint64_t seed);

}  // namespace gwrl::envs
