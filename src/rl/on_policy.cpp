// collect_rollouts / train of SB3 2.2 (on_policy_algorithm.py, ppo.py, a2c.py) on the fused
// actor-critic. Minibatch gradients are computed in a fixed number of row chunks (two for
// minibatches of 64 or more) whatever the thread count, so results do not depend on it.
#include "rl/on_policy.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace gwrl::rl {
namespace {

constexpr uint64_t kInitStream = 0x696e6974, kRolloutStream = 0x726f6c6c, kTrainStream = 0x7472616e;

int grad_chunks(int minibatch) { return minibatch >= 64 ? 2 : 1; }

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

}  // namespace

uint64_t training_episode_seed(uint64_t seed, int slot, uint64_t episode) {
  return mix_seed(mix_seed(seed, 0x65706973ULL + static_cast<uint64_t>(slot)), episode);
}

OnPolicyTrainer::OnPolicyTrainer(const envs::Env& prototype, ObservationEncoder& encoder,
                                 const AlgoConfig& config, uint64_t seed, int threads)
    : config_(config),
      seed_(seed),
      threads_(std::max(1, threads)),
      encoder_(encoder),
      buffer_(config.n_steps, config.n_envs, encoder.dim(),
              prototype.action_space().discrete ? 1 : prototype.action_space().n) {
  config_.validate();
  Rng init_rng(mix_seed(seed, kInitStream));
  policy_ = std::make_unique<ActorCriticPolicy>(encoder.dim(), prototype.action_space(),
                                                config_.policy, init_rng);
  FlatOptimizer::Options o;
  if (config_.optimizer == "adam") {
    o.kind = FlatOptimizer::Kind::adam;
    o.beta1 = config_.adam_beta1;
    o.beta2 = config_.adam_beta2;
    o.eps = config_.adam_eps;
  } else {
    o.kind = FlatOptimizer::Kind::rmsprop;
    o.alpha = config_.rms_alpha;
    o.eps = config_.rms_eps;
  }
  optimizer_ = std::make_unique<FlatOptimizer>(policy_->num_params(), o);
  grads_.assign(policy_->num_params(), 0.0f);
  chunk_ws_.resize(2);
  chunk_grads_.assign(2, AlignedFloats(policy_->num_params(), 0.0f));
  slots_.resize(config_.n_envs);
  for (int e = 0; e < config_.n_envs; ++e) {
    slots_[e].env = prototype.clone();
    slots_[e].env->set_render(encoder_.needs_image());
    reset_slot(slots_[e]);
  }
  features_.assign(static_cast<size_t>(config_.n_envs) * encoder_.dim(), 0.0f);
  encode_slots();
}

void OnPolicyTrainer::reset_slot(EnvSlot& slot) {
  const int index = static_cast<int>(&slot - slots_.data());
  slot.episode_seed = training_episode_seed(seed_, index, slot.episodes_started++);
  slot.obs = slot.env->reset(slot.episode_seed);
  slot.episode_actions.clear();
  slot.episode_return = 0;
  slot.episode_length = 0;
}

void OnPolicyTrainer::encode_slots() {
  std::vector<const envs::Observation*> ptrs;
  ptrs.reserve(slots_.size());
  for (const auto& s : slots_) ptrs.push_back(&s.obs);
  encoder_.encode(ptrs.data(), static_cast<int>(ptrs.size()), features_.data());
}

double OnPolicyTrainer::mean_episode_return() const {
  if (window_.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (const auto& e : window_) s += e.ret;
  return s / static_cast<double>(window_.size());
}

double OnPolicyTrainer::mean_episode_length() const {
  if (window_.empty()) return std::numeric_limits<double>::quiet_NaN();
  double s = 0;
  for (const auto& e : window_) s += e.length;
  return s / static_cast<double>(window_.size());
}

bool OnPolicyTrainer::collect_rollout(const std::atomic<bool>* cancel) {
  Rng rng(mix_seed(mix_seed(seed_, kRolloutStream), static_cast<uint64_t>(state_.iteration)));
  const int n = config_.n_envs, d = encoder_.dim(), ad = buffer_.action_dim();
  const envs::ActionSpace& space = policy_->action_space();
  std::vector<float> clipped(ad);
  std::vector<int> truncated;
  std::vector<envs::Observation> terminal_obs;
  std::vector<const envs::Observation*> terminal_ptrs;
  AlignedFloats terminal_features, terminal_values;
  buffer_.reset();
  while (!buffer_.full()) {
    if (cancel && cancel->load(std::memory_order_relaxed)) return false;
    float* obs = buffer_.obs_slot();
    std::memcpy(obs, features_.data(), sizeof(float) * n * d);
    uint8_t* starts = buffer_.episode_start_slot();
    for (int e = 0; e < n; ++e) starts[e] = slots_[e].episode_start ? 1 : 0;
    float* actions = buffer_.action_slot();
    policy_->act(obs, n, /*deterministic=*/false, rng, rollout_ws_, actions, buffer_.value_slot(),
                 buffer_.log_prob_slot());
    float* rewards = buffer_.reward_slot();
    truncated.clear();
    terminal_obs.clear();
    for (int e = 0; e < n; ++e) {
      EnvSlot& slot = slots_[e];
      const float* a = actions + static_cast<size_t>(e) * ad;
      if (!space.discrete) {
        // The env sees the action clipped to the box; the buffer keeps the raw sample.
        for (int k = 0; k < ad; ++k) clipped[k] = std::clamp(a[k], space.low, space.high);
        a = clipped.data();
      }
      envs::StepResult r = slot.env->step(std::span<const float>(a, ad));
      slot.episode_actions.insert(slot.episode_actions.end(), a, a + ad);
      slot.episode_return += r.reward;
      ++slot.episode_length;
      rewards[e] = r.reward;
      const bool done = r.terminated || r.truncated;
      if (done) {
        window_.push_back({slot.episode_return, slot.episode_length});
        while (static_cast<int>(window_.size()) > config_.stats_window) window_.pop_front();
        if (r.truncated && !r.terminated) {
          truncated.push_back(e);
          terminal_obs.push_back(std::move(r.obs));
        }
        reset_slot(slot);
      } else {
        slot.obs = std::move(r.obs);
      }
      slot.episode_start = done;
    }
    if (!truncated.empty()) {
      // Time-limit steps bootstrap from the terminal observation (SB3 TimeLimit handling).
      const int m = static_cast<int>(truncated.size());
      terminal_ptrs.clear();
      for (const auto& o : terminal_obs) terminal_ptrs.push_back(&o);
      terminal_features.resize(static_cast<size_t>(m) * d);
      terminal_values.resize(m);
      encoder_.encode(terminal_ptrs.data(), m, terminal_features.data());
      policy_->predict_values(terminal_features.data(), m, rollout_ws_, terminal_values.data());
      for (int i = 0; i < m; ++i)
        rewards[truncated[i]] += static_cast<float>(config_.gamma) * terminal_values[i];
    }
    encode_slots();
    state_.num_timesteps += n;
    buffer_.commit();
  }
  std::vector<float> last_values(n);
  std::vector<uint8_t> dones(n);
  policy_->predict_values(features_.data(), n, rollout_ws_, last_values.data());
  for (int e = 0; e < n; ++e) dones[e] = slots_[e].episode_start ? 1 : 0;
  buffer_.compute_returns_and_advantage(last_values.data(), dones.data(),
                                        static_cast<float>(config_.gamma),
                                        static_cast<float>(config_.gae_lambda));
  return true;
}

double OnPolicyTrainer::current_lr(int64_t total_steps) const {
  if (config_.lr_schedule == "linear" && total_steps > 0) {
    const double progress_remaining =
        1.0 - static_cast<double>(state_.num_timesteps) / static_cast<double>(total_steps);
    return config_.learning_rate * progress_remaining;
  }
  return config_.learning_rate;
}

LossTerms OnPolicyTrainer::update_minibatch(const std::vector<int64_t>& indices, size_t begin,
                                            size_t end, bool* skip_for_kl, double target_kl) {
  const int m = static_cast<int>(end - begin), d = encoder_.dim(), ad = buffer_.action_dim();
  const bool ppo = config_.algo == Algo::ppo;
  mb_obs_.resize(static_cast<size_t>(m) * d);
  mb_actions_.resize(static_cast<size_t>(m) * ad);
  mb_old_logp_.resize(m);
  mb_adv_.resize(m);
  mb_returns_.resize(m);
  d_logp_.resize(m);
  d_entropy_.resize(m);
  d_value_.resize(m);
  for (int i = 0; i < m; ++i) {
    const size_t j = static_cast<size_t>(indices[begin + i]);
    std::memcpy(&mb_obs_[static_cast<size_t>(i) * d], buffer_.obs() + j * d, sizeof(float) * d);
    std::memcpy(&mb_actions_[static_cast<size_t>(i) * ad], buffer_.actions() + j * ad,
                sizeof(float) * ad);
    mb_old_logp_[i] = buffer_.log_probs()[j];
    mb_adv_[i] = buffer_.advantages()[j];
    mb_returns_[i] = buffer_.returns()[j];
  }
  if (config_.normalize_advantage && m > 1) normalize_advantages(mb_adv_.data(), m);

  const LossCoefficients c{static_cast<float>(config_.clip_range),
                           static_cast<float>(config_.ent_coef),
                           static_cast<float>(config_.vf_coef)};
  const int chunks = grad_chunks(m);
  const float inv_total = 1.0f / static_cast<float>(m);
  LossTerms terms[2];
  const int half = m / 2;
#pragma omp parallel for num_threads(threads_) if (threads_ > 1 && chunks > 1) schedule(static, 1)
  for (int k = 0; k < chunks; ++k) {
    const int lo = chunks == 1 ? 0 : (k == 0 ? 0 : half);
    const int hi = chunks == 1 ? m : (k == 0 ? half : m);
    const int nk = hi - lo;
    PolicyWorkspace& ws = chunk_ws_[k];
    AlignedFloats& g = chunk_grads_[k];
    std::fill(g.begin(), g.end(), 0.0f);
    const float* obs = mb_obs_.data() + static_cast<size_t>(lo) * d;
    const float* act = mb_actions_.data() + static_cast<size_t>(lo) * ad;
    policy_->evaluate_actions(obs, act, nk, ws);
    terms[k] = ppo ? ppo_loss(nk, inv_total, ws.log_prob.data(), mb_old_logp_.data() + lo,
                              mb_adv_.data() + lo, ws.value.data(), mb_returns_.data() + lo,
                              ws.entropy.data(), c, d_logp_.data() + lo, d_entropy_.data() + lo,
                              d_value_.data() + lo)
                   : a2c_loss(nk, inv_total, ws.log_prob.data(), mb_adv_.data() + lo,
                              ws.value.data(), mb_returns_.data() + lo, ws.entropy.data(), c,
                              d_logp_.data() + lo, d_entropy_.data() + lo, d_value_.data() + lo);
    policy_->backward(obs, act, nk, ws, d_logp_.data() + lo, d_entropy_.data() + lo,
                      d_value_.data() + lo, g.data());
  }
  LossTerms total = terms[0];
  if (chunks > 1) total += terms[1];
  if (ppo && target_kl > 0 && total.approx_kl > 1.5 * target_kl) {
    *skip_for_kl = true;
    return total;
  }
  const size_t np = grads_.size();
  std::copy(chunk_grads_[0].begin(), chunk_grads_[0].end(), grads_.begin());
  if (chunks > 1)
    for (size_t i = 0; i < np; ++i) grads_[i] += chunk_grads_[1][i];
  clip_grad_norm(grads_.data(), np, config_.max_grad_norm);
  optimizer_->step(policy_->params().data(), grads_.data(), current_lr_);
  return total;
}

void OnPolicyTrainer::train(int64_t total_steps, const MetricsSink& metrics) {
  current_lr_ = current_lr(total_steps);
  const int size = buffer_.size();
  const int64_t step = state_.num_timesteps;
  auto emit = [&](const char* name, double value) {
    if (metrics) metrics(step, name, value);
  };
  if (config_.algo == Algo::ppo) {
    Rng rng(mix_seed(mix_seed(seed_, kTrainStream), static_cast<uint64_t>(state_.iteration)));
    std::vector<double> entropy_losses, pg_losses, value_losses, clip_fractions, approx_kls;
    LossTerms last;
    bool continue_training = true;
    for (int epoch = 0; epoch < config_.n_epochs && continue_training; ++epoch) {
      approx_kls.clear();  // SB3 resets approx_kl_divs every epoch
      const std::vector<int64_t> perm = rng.permutation(size);
      for (int begin = 0; begin < size; begin += config_.batch_size) {
        const int end = std::min(size, begin + config_.batch_size);
        bool skip = false;
        last = update_minibatch(perm, begin, end, &skip, config_.target_kl);
        pg_losses.push_back(last.policy_loss);
        value_losses.push_back(last.value_loss);
        entropy_losses.push_back(last.entropy_loss);
        clip_fractions.push_back(last.clip_fraction);
        approx_kls.push_back(last.approx_kl);
        if (skip) {
          continue_training = false;
          break;
        }
      }
      ++state_.n_updates;
    }
    emit("train/entropy_loss", mean_of(entropy_losses));
    emit("train/policy_gradient_loss", mean_of(pg_losses));
    emit("train/value_loss", mean_of(value_losses));
    emit("train/approx_kl", mean_of(approx_kls));
    emit("train/clip_fraction", mean_of(clip_fractions));
    emit("train/loss", last.total(config_.ent_coef, config_.vf_coef));
    emit("train/clip_range", config_.clip_range);
  } else {
    std::vector<int64_t> all(size);
    std::iota(all.begin(), all.end(), 0);
    bool skip = false;
    const LossTerms t = update_minibatch(all, 0, size, &skip, 0.0);
    ++state_.n_updates;
    emit("train/entropy_loss", t.entropy_loss);
    emit("train/policy_loss", t.policy_loss);
    emit("train/value_loss", t.value_loss);
  }
  emit("train/explained_variance", explained_variance(buffer_.values(), buffer_.returns(), size));
  emit("train/n_updates", static_cast<double>(state_.n_updates));
  emit("train/learning_rate", current_lr_);
  if (!policy_->action_space().discrete) {
    double s = 0;
    for (int k = 0; k < policy_->head_dim(); ++k) s += std::exp(policy_->log_std()[k]);
    emit("train/std", s / policy_->head_dim());
  }
}

void OnPolicyTrainer::log_rollout(const MetricsSink& metrics, double fps) const {
  if (!metrics) return;
  const int64_t step = state_.num_timesteps;
  if (!window_.empty()) {
    metrics(step, "rollout/ep_rew_mean", mean_episode_return());
    metrics(step, "rollout/ep_len_mean", mean_episode_length());
  }
  metrics(step, "time/fps", fps);
  metrics(step, "time/iterations", static_cast<double>(state_.iteration));
  metrics(step, "time/total_timesteps", static_cast<double>(step));
}

bool OnPolicyTrainer::learn(int64_t total_steps, const MetricsSink& metrics,
                            const std::function<void(const OnPolicyTrainer&)>& after_iteration,
                            const std::atomic<bool>* cancel) {
  const auto start = std::chrono::steady_clock::now();
  const int64_t start_steps = state_.num_timesteps;
  while (state_.num_timesteps < total_steps) {
    if (!collect_rollout(cancel)) return false;
    ++state_.iteration;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    log_rollout(metrics,
                static_cast<double>(state_.num_timesteps - start_steps) / std::max(elapsed, 1e-9));
    train(total_steps, metrics);
    if (after_iteration) after_iteration(*this);
  }
  return true;
}

TrainerState OnPolicyTrainer::save_state() const {
  TrainerState s = state_;
  s.opt_m = optimizer_->first_moment();
  s.opt_v = optimizer_->second_moment();
  s.opt_steps = optimizer_->step_count();
  s.slots.clear();
  for (const auto& slot : slots_)
    s.slots.push_back({slot.episodes_started, slot.episode_seed, slot.episode_actions,
                       slot.episode_return, slot.episode_length, slot.episode_start});
  s.episode_window.assign(window_.begin(), window_.end());
  return s;
}

void OnPolicyTrainer::load_state(const TrainerState& s) {
  if (s.slots.size() != slots_.size())
    throw std::runtime_error("trainer state: saved with " + std::to_string(s.slots.size()) +
                             " environments, this run has " + std::to_string(slots_.size()));
  if (s.opt_v.size() != optimizer_->second_moment().size() ||
      s.opt_m.size() != optimizer_->first_moment().size())
    throw std::runtime_error("trainer state: optimiser state does not match the policy");
  state_ = s;
  state_.slots.clear();
  state_.episode_window.clear();
  state_.opt_m.clear();
  state_.opt_v.clear();
  optimizer_->first_moment() = s.opt_m;
  optimizer_->second_moment() = s.opt_v;
  optimizer_->set_step_count(s.opt_steps);
  const int ad = buffer_.action_dim();
  for (size_t e = 0; e < slots_.size(); ++e) {
    EnvSlot& slot = slots_[e];
    const auto& saved = s.slots[e];
    if (saved.actions.size() % ad != 0)
      throw std::runtime_error("trainer state: episode actions do not divide into actions");
    slot.episodes_started = saved.episodes_started;
    slot.episode_seed = saved.episode_seed;
    slot.obs = slot.env->reset(saved.episode_seed);
    for (size_t i = 0; i < saved.actions.size(); i += ad) {
      envs::StepResult r = slot.env->step(std::span<const float>(&saved.actions[i], ad));
      slot.obs = std::move(r.obs);
    }
    slot.episode_actions = saved.actions;
    slot.episode_return = saved.episode_return;
    slot.episode_length = saved.episode_length;
    slot.episode_start = saved.episode_start;
  }
  window_.assign(s.episode_window.begin(), s.episode_window.end());
  encode_slots();
}

}  // namespace gwrl::rl
