// Uniform actions and evaluation episode seeds (see random_policy.h).
#include "envs/random_policy.h"

namespace gwrl::envs {

uint64_t episode_seed(uint64_t seed, int64_t episode) { return mix_seed(seed, uint64_t(episode)); }

void sample_uniform_action(const ActionSpace& space, Rng& rng, float* out) {
  if (space.discrete) {
    out[0] = float(rng.randint(0, space.n - 1));
    return;
  }
  for (int d = 0; d < space.n; ++d) out[d] = rng.uniform(space.low, space.high);
}

}  // namespace gwrl::envs
