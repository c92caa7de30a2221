// VecEnv: automatic reset keeping the terminal observation, as SB3's DummyVecEnv does.
#include "envs/vec_env.h"

#include <stdexcept>
#include <string>

namespace gwrl::envs {

VecEnv::VecEnv(const Env& prototype, int n, uint64_t seed) : seed_(seed) {
  if (n <= 0) throw std::invalid_argument("VecEnv needs at least one copy, got " + std::to_string(n));
  for (int i = 0; i < n; ++i) envs_.push_back(prototype.clone());
  episode_index_.assign(size_t(n), 0);
  running_return_.assign(size_t(n), 0.0);
  running_length_.assign(size_t(n), 0);
}

int VecEnv::action_width() const {
  const ActionSpace a = envs_.front()->action_space();
  return a.discrete ? 1 : a.n;
}

void VecEnv::set_render(bool render) {
  for (auto& e : envs_) e->set_render(render);
}

Observation VecEnv::start_episode(int i) {
  const uint64_t seed = mix_seed(mix_seed(seed_, uint64_t(i)), uint64_t(episode_index_[size_t(i)]));
  ++episode_index_[size_t(i)];
  running_return_[size_t(i)] = 0.0;
  running_length_[size_t(i)] = 0;
  return envs_[size_t(i)]->reset(seed);
}

std::vector<Observation> VecEnv::reset() {
  std::vector<Observation> obs;
  for (int i = 0; i < size(); ++i) {
    episode_index_[size_t(i)] = 0;
    obs.push_back(start_episode(i));
  }
  started_ = true;
  return obs;
}

VecStepResult VecEnv::step(std::span<const float> actions) {
  if (!started_) throw std::logic_error("VecEnv::step() before reset()");
  const int width = action_width();
  if (actions.size() != size_t(size()) * width)
    throw std::invalid_argument("VecEnv::step: expected " + std::to_string(size() * width) +
                                " action values, got " + std::to_string(actions.size()));
  const auto n = size_t(size());
  VecStepResult r;
  r.obs.resize(n);
  r.rewards.resize(n);
  r.terminated.resize(n);
  r.truncated.resize(n);
  r.terminal_obs.resize(n);
  r.episode_returns.assign(n, 0.0);
  r.episode_lengths.assign(n, 0);
  for (size_t i = 0; i < n; ++i) {
    StepResult s = envs_[i]->step(actions.subspan(i * width, size_t(width)));
    running_return_[i] += s.reward;
    ++running_length_[i];
    r.rewards[i] = s.reward;
    r.terminated[i] = s.terminated;
    r.truncated[i] = s.truncated;
    if (s.terminated || s.truncated) {
      r.episode_returns[i] = running_return_[i];
      r.episode_lengths[i] = running_length_[i];
      ++episodes_finished_;
      r.terminal_obs[i] = std::move(s.obs);
      r.obs[i] = start_episode(int(i));
    } else {
      r.obs[i] = std::move(s.obs);
    }
  }
  return r;
}

}  // namespace gwrl::envs
