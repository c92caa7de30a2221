// What the uniformly random policy, the chance level the paper subtracts from every
// reported return, needs from an environment: uniform actions and the episodes' reset seeds
// (rl::random_policy_return runs it; docs/design.md section 7).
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

}  // namespace gwrl::envs
