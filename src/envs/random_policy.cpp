// Uniform random policy evaluation.
#include "envs/random_policy.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace gwrl::envs {
namespace {
constexpr uint64_t kActionStream = 0x41435449ULL;  // "ACTI"
}

uint64_t episode_seed(uint64_t seed, int64_t episode) { return mix_seed(seed, uint64_t(episode)); }

void sample_uniform_action(const ActionSpace& space, Rng& rng, float* out) {
  if (space.discrete) {
    out[0] = float(rng.randint(0, space.n - 1));
    return;
  }
  for (int d = 0; d < space.n; ++d) out[d] = rng.uniform(space.low, space.high);
}

ReturnStats random_policy_return(const Env& prototype, int64_t episodes, uint64_t seed) {
  if (episodes <= 0) throw std::invalid_argument("random_policy_return needs episodes > 0");
  auto env = prototype.clone();
  env->set_render(false);
  const ActionSpace space = env->action_space();
  std::vector<float> action(size_t(space.discrete ? 1 : space.n));
  double sum = 0, sum_sq = 0, length = 0, terminations = 0;
  for (int64_t k = 0; k < episodes; ++k) {
    Rng rng(mix_seed(seed ^ kActionStream, uint64_t(k)));
    env->reset(episode_seed(seed, k));
    double ret = 0;
    for (int t = 0;; ++t) {
      sample_uniform_action(space, rng, action.data());
      const StepResult s = env->step(action);
      ret += s.reward;
      if (s.terminated || s.truncated) {
        length += t + 1;
        terminations += s.terminated ? 1 : 0;
        break;
      }
    }
    sum += ret;
    sum_sq += ret * ret;
  }
  ReturnStats st;
  st.episodes = episodes;
  st.mean_return = sum / double(episodes);
  st.std_return = std::sqrt(std::max(0.0, sum_sq / double(episodes) - st.mean_return * st.mean_return));
  st.mean_length = length / double(episodes);
  st.terminated_fraction = terminations / double(episodes);
  return st;
}

}  // namespace gwrl::envs
