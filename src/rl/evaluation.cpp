// Batched evaluation over many episodes, the random baseline, and the live-episode runner.
#include "rl/evaluation.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "envs/random_policy.h"

namespace gwrl::rl {
namespace {

constexpr uint64_t kEvalActionStream = 0x61637473;

Rng episode_action_rng(uint64_t seed, int episode) {
  return Rng(mix_seed(mix_seed(seed, kEvalActionStream), static_cast<uint64_t>(episode)));
}

void finish(EvalResult& r, int terminated) {
  const double n = static_cast<double>(r.returns.size());
  double s = 0, l = 0;
  for (size_t i = 0; i < r.returns.size(); ++i) {
    s += r.returns[i];
    l += r.lengths[i];
  }
  r.mean_return = s / n;
  r.mean_length = l / n;
  double v = 0;
  for (double x : r.returns) v += (x - r.mean_return) * (x - r.mean_return);
  r.std_return = std::sqrt(v / n);
  r.terminated_fraction = terminated / n;
}

void check_options(const EvalOptions& o) {
  if (o.episodes < 1) throw std::invalid_argument("evaluation: episodes must be >= 1");
  if (o.parallel_episodes < 1)
    throw std::invalid_argument("evaluation: parallel_episodes must be >= 1");
}

// How run_episodes provides images: never (but always when tracing), or on demand: the
// chooser calls render(i) for the active slots whose image it reads, and gets the image the
// step would have rendered, so results are those of rendering every step.
enum class Images { kNone, kOnDemand };

// Runs episodes in parallel slots; `choose(obs, steps, action_rngs, sensor_rngs, render,
// actions)` fills the actions of the active slots (steps: actions taken so far in each
// episode) and returns the features the policy read, [active, dim] (empty when it reads none).
template <typename Choose>
EvalResult run_episodes(const envs::Env& prototype, const EvalOptions& options, Images images,
                        Choose&& choose) {
  check_options(options);
  const envs::ActionSpace space = prototype.action_space();
  const int ad = space.discrete ? 1 : space.n;
  const int slots = std::min(options.episodes, options.parallel_episodes);
  struct Slot {
    std::unique_ptr<envs::Env> env;
    envs::Observation obs;
    Rng rng{0}, sensor{0};
    int episode = -1;
    double ret = 0;
    int length = 0;
  };
  std::vector<Slot> s(slots);
  EvalResult result;
  result.returns.assign(options.episodes, 0.0);
  result.lengths.assign(options.episodes, 0);
  int next = 0, terminated = 0;
  auto start = [&](Slot& slot) {
    if (next >= options.episodes) {
      slot.episode = -1;
      return;
    }
    slot.episode = next++;
    slot.obs = slot.env->reset(eval_episode_seed(options.seed, slot.episode));
    slot.rng = episode_action_rng(options.seed, slot.episode);
    slot.sensor = sensor_rng(options.seed, slot.episode);
    slot.ret = 0;
    slot.length = 0;
  };
  const bool tracing = static_cast<bool>(options.on_step);
  for (auto& slot : s) {
    slot.env = prototype.clone();
    slot.env->set_render(tracing);
    start(slot);
  }
  std::vector<Slot*> active;
  std::vector<const envs::Observation*> obs;
  std::vector<Rng*> rngs, sensors;
  std::vector<int> steps;
  std::vector<float> actions, clipped(ad), state;
  const std::function<void(int)> render = [&](int i) {
    envs::Observation& o = active[size_t(i)]->obs;
    if (o.image.empty()) o.image = active[size_t(i)]->env->observe().image;
  };
  const std::function<void(int)> no_render;
  for (;;) {
    active.clear();
    for (auto& slot : s)
      if (slot.episode >= 0) active.push_back(&slot);
    if (active.empty()) break;
    obs.clear();
    rngs.clear();
    sensors.clear();
    steps.clear();
    for (Slot* slot : active) {
      obs.push_back(&slot->obs);
      rngs.push_back(&slot->rng);
      sensors.push_back(&slot->sensor);
      steps.push_back(slot->length);
    }
    actions.resize(active.size() * ad);
    const std::span<const float> features =
        choose(obs, steps, rngs, sensors, images == Images::kOnDemand ? render : no_render,
               actions.data());
    const size_t dim = features.size() / active.size();
    for (size_t i = 0; i < active.size(); ++i) {
      Slot& slot = *active[i];
      const float* a = actions.data() + i * ad;
      if (!space.discrete) {
        for (int k = 0; k < ad; ++k) clipped[k] = std::clamp(a[k], space.low, space.high);
        a = clipped.data();
      }
      if (tracing) state = slot.env->state();
      envs::StepResult r = slot.env->step(std::span<const float>(a, ad));
      if (tracing)
        options.on_step({slot.episode, slot.length, &slot.obs, state,
                         features.subspan(i * dim, dim), std::span<const float>(a, ad), r.reward,
                         r.terminated, r.truncated});
      slot.ret += r.reward;
      ++slot.length;
      if (r.terminated || r.truncated) {
        result.returns[slot.episode] = slot.ret;
        result.lengths[slot.episode] = slot.length;
        if (r.terminated) ++terminated;
        start(slot);
      } else {
        slot.obs = std::move(r.obs);
      }
    }
  }
  finish(result, terminated);
  return result;
}

}  // namespace

uint64_t eval_episode_seed(uint64_t seed, int episode) { return envs::episode_seed(seed, episode); }

EvalResult evaluate_policy(const ActorCriticPolicy& policy, const envs::Env& prototype,
                           ObservationEncoder& encoder, const EvalOptions& options) {
  SensorModel sensors(encoder, nullptr, {});
  return evaluate_policy(policy, prototype, sensors, options);
}

EvalResult evaluate_policy(const ActorCriticPolicy& policy, const envs::Env& prototype,
                           SensorModel& sensors, const EvalOptions& options) {
  if (sensors.dim() != policy.obs_dim())
    throw std::invalid_argument("evaluation: the observation has " + std::to_string(sensors.dim()) +
                                " features, the policy expects " +
                                std::to_string(policy.obs_dim()));
  PolicyWorkspace ws;
  AlignedFloats features;
  const int ad = policy.action_dim();
  return run_episodes(
      prototype, options, sensors.needs_image() ? Images::kOnDemand : Images::kNone,
      [&](const std::vector<const envs::Observation*>& obs, const std::vector<int>& steps,
          const std::vector<Rng*>& rngs, const std::vector<Rng*>& sensor_rngs,
          const std::function<void(int)>& render, float* actions) {
        const int n = static_cast<int>(obs.size());
        features.resize(static_cast<size_t>(n) * sensors.dim());
        sensors.features(obs.data(), steps.data(), sensor_rngs.data(), n, features.data(), render);
        policy.forward(features.data(), n, ws);
        for (int i = 0; i < n; ++i)
          policy.select_action(ws, i, options.deterministic, *rngs[i],
                               actions + static_cast<size_t>(i) * ad);
        return std::span<const float>(features.data(), features.size());
      });
}

EvalResult random_policy_return(const envs::Env& prototype, const EvalOptions& options) {
  const envs::ActionSpace space = prototype.action_space();
  const int ad = space.discrete ? 1 : space.n;
  return run_episodes(prototype, options, Images::kNone,
                      [&](const std::vector<const envs::Observation*>& obs, const std::vector<int>&,
                          const std::vector<Rng*>& rngs, const std::vector<Rng*>&,
                          const std::function<void(int)>&, float* actions) {
                        for (size_t i = 0; i < obs.size(); ++i)
                          envs::sample_uniform_action(space, *rngs[i], actions + i * ad);
                        return std::span<const float>();
                      });
}

double normalised_return(double mean_return, double random_mean_return) {
  return mean_return - random_mean_return;
}

NormalisedEval evaluate_normalised(const ActorCriticPolicy& policy, const envs::Env& prototype,
                                   ObservationEncoder& encoder, const EvalOptions& options,
                                   double random_mean_return) {
  SensorModel sensors(encoder, nullptr, {});
  return evaluate_normalised(policy, prototype, sensors, options, random_mean_return);
}

NormalisedEval evaluate_normalised(const ActorCriticPolicy& policy, const envs::Env& prototype,
                                   SensorModel& sensors, const EvalOptions& options,
                                   double random_mean_return) {
  NormalisedEval r;
  r.eval = evaluate_policy(policy, prototype, sensors, options);
  r.random_mean_return = random_mean_return;
  r.normalised_return = normalised_return(r.eval.mean_return, random_mean_return);
  return r;
}

LiveEpisode::LiveEpisode(const ActorCriticPolicy& policy, const envs::Env& prototype,
                         ObservationEncoder& encoder, uint64_t seed, bool deterministic)
    : LiveEpisode(policy, prototype,
                  std::make_unique<SensorModel>(encoder, nullptr, SensorCondition{}), seed,
                  deterministic) {}

LiveEpisode::LiveEpisode(const ActorCriticPolicy& policy, const envs::Env& prototype,
                         std::unique_ptr<SensorModel> sensors, uint64_t seed, bool deterministic)
    : policy_(policy),
      sensors_(std::move(sensors)),
      env_(prototype.clone()),
      rng_(episode_action_rng(seed, 0)),
      sensor_rng_(sensor_rng(seed, 0)),
      deterministic_(deterministic) {
  if (sensors_->dim() != policy.obs_dim())
    throw std::invalid_argument("live episode: observation has " + std::to_string(sensors_->dim()) +
                                " features, the policy expects " +
                                std::to_string(policy.obs_dim()));
  env_->set_render(true);
  obs_ = env_->reset(eval_episode_seed(seed, 0));
  capture(obs_);
}

void LiveEpisode::capture(const envs::Observation& obs) {
  frame_.image = obs.image.empty() ? env_->observe().image : obs.image;
  frame_.attr = obs.attr;
  frame_.state = env_->state();
  sense();
}

void LiveEpisode::set_sensors(const SensorCondition& c) {
  sensors_->set_condition(c);
  sense();
}

void LiveEpisode::sense() {
  const envs::Observation* p = &obs_;
  Rng* r = &sensor_rng_;
  features_.resize(sensors_->dim());
  sensors_->features(&p, &frame_.step, &r, 1, features_.data());
  frame_.source = sensors_->source(0);
  frame_.sensor_condition = sensors_->condition().label();
}

const envs::Observation& LiveEpisode::reading() const { return sensors_->reading(0); }

const EpisodeFrame& LiveEpisode::step() {
  if (done()) throw std::logic_error("live episode: the episode is over");
  policy_.forward(features_.data(), 1, ws_);
  std::vector<float> action(policy_.action_dim());
  policy_.select_action(ws_, 0, deterministic_, rng_, action.data());
  const envs::ActionSpace& space = policy_.action_space();
  if (!space.discrete)
    for (auto& a : action) a = std::clamp(a, space.low, space.high);
  envs::StepResult r = env_->step(action);
  frame_.step += 1;
  frame_.action = action;
  frame_.reward = r.reward;
  frame_.episode_return += r.reward;
  frame_.terminated = r.terminated;
  frame_.truncated = r.truncated;
  obs_ = std::move(r.obs);
  capture(obs_);
  return frame_;
}

}  // namespace gwrl::rl
