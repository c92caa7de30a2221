// The on-policy loop: truncation bootstrapping in the collected rewards, short PPO / A2C
// runs that learn the toy environment, and resume == uninterrupted.
#include <gtest/gtest.h>

#include <cmath>

#include "rl/observation.h"
#include "rl/on_policy.h"
#include "rl/toy_env.h"

namespace gwrl::rl {
namespace {

using testing::SignEnv;

// Mean deterministic return of the trainer's policy over `episodes` fresh episodes.
double greedy_return(const OnPolicyTrainer& t, envs::Env& env, int episodes) {
  PolicyWorkspace ws;
  Rng rng(99);
  double total = 0;
  for (int e = 0; e < episodes; ++e) {
    envs::Observation obs = env.reset(1000 + e);
    for (;;) {
      float a[1], v, lp;
      t.policy().act(obs.attr.data(), 1, true, rng, ws, a, &v, &lp);
      envs::StepResult r = env.step(std::span<const float>(a, 1));
      total += r.reward;
      obs = r.obs;
      if (r.terminated || r.truncated) break;
    }
  }
  return total / episodes;
}

TEST(Trainer, TruncatedStepsBootstrapFromTheTerminalObservation) {
  SignEnv env(true, 5);
  auto enc = make_observation_encoder("attr", env, {});
  AlgoConfig cfg = ppo_defaults();
  cfg.n_steps = 7;
  cfg.gamma = 0.9;
  OnPolicyTrainer t(env, *enc, cfg, 4);
  ASSERT_TRUE(t.collect_rollout());
  const RolloutBuffer& b = t.rollout_buffer();
  // Replay the first episode (5 steps, truncated) to get raw rewards and its final obs.
  SignEnv replay(true, 5);
  envs::Observation obs = replay.reset(training_episode_seed(4, 0, 0));
  for (int s = 0; s < 7; ++s) {
    EXPECT_EQ(b.episode_starts()[s], s == 0 || s == 5) << s;
    envs::StepResult r = replay.step(std::span<const float>(b.actions() + s, 1));
    float expected = r.reward;
    if (s == 4) {
      ASSERT_TRUE(r.truncated);
      PolicyWorkspace ws;
      float v;
      t.policy().predict_values(r.obs.attr.data(), 1, ws, &v);
      expected += 0.9f * v;
      obs = replay.reset(training_episode_seed(4, 0, 1));
    }
    EXPECT_FLOAT_EQ(b.rewards()[s], expected) << "step " << s;
  }
}

TEST(Trainer, TerminatedStepsDoNotBootstrap) {
  SignEnv env(true, 50, /*terminate_on_wrong=*/true);
  auto enc = make_observation_encoder("attr", env, {});
  AlgoConfig cfg = ppo_defaults();
  cfg.n_steps = 40;
  OnPolicyTrainer t(env, *enc, cfg, 5);
  ASSERT_TRUE(t.collect_rollout());
  const RolloutBuffer& b = t.rollout_buffer();
  int ends = 0;
  for (int s = 0; s + 1 < 40; ++s)
    if (b.episode_starts()[s + 1]) {
      ++ends;
      EXPECT_EQ(b.rewards()[s], 0.0f);  // a wrong action: reward 0, nothing added
    }
  EXPECT_GT(ends, 3);
}

TEST(Trainer, PpoLearnsTheDiscreteToyTask) {
  SignEnv env(true, 10);
  auto enc = make_observation_encoder("attr", env, {});
  AlgoConfig cfg = ppo_defaults();
  cfg.n_steps = 256;
  cfg.n_envs = 2;
  cfg.learning_rate = 1e-3;
  OnPolicyTrainer t(env, *enc, cfg, 1);
  SignEnv eval(true, 10);
  const double before = greedy_return(t, eval, 50);
  double last_rew = 0;
  ASSERT_TRUE(t.learn(6000, [&](int64_t, std::string_view name, double v) {
    if (name == "rollout/ep_rew_mean") last_rew = v;
  }));
  const double after = greedy_return(t, eval, 50);
  EXPECT_GE(t.num_timesteps(), 6000);
  EXPECT_GT(after, 9.5) << "before " << before;
  EXPECT_GT(last_rew, 8.0);
}

TEST(Trainer, PpoLearnsTheContinuousToyTask) {
  SignEnv env(false, 10);
  auto enc = make_observation_encoder("attr", env, {});
  AlgoConfig cfg = ppo_defaults();
  cfg.n_steps = 512;
  cfg.learning_rate = 1e-3;
  OnPolicyTrainer t(env, *enc, cfg, 2);
  ASSERT_TRUE(t.learn(15000, {}));
  SignEnv eval(false, 10);
  // A random N(0,1) action scores about -20 per episode; the mean action must track x.
  EXPECT_GT(greedy_return(t, eval, 50), -1.5);
}

TEST(Trainer, A2cLearnsTheDiscreteToyTask) {
  SignEnv env(true, 10);
  auto enc = make_observation_encoder("attr", env, {});
  AlgoConfig cfg = algo_preset("a2c");
  cfg.n_envs = 4;
  OnPolicyTrainer t(env, *enc, cfg, 3);
  ASSERT_TRUE(t.learn(8000, {}));
  SignEnv eval(true, 10);
  EXPECT_GT(greedy_return(t, eval, 50), 9.0);
}

TEST(Trainer, ResumeEqualsUninterrupted) {
  for (Algo algo : {Algo::ppo, Algo::a2c}) {
    SignEnv env(false, 7);  // episodes of 7 steps straddle the rollout boundaries
    auto enc = make_observation_encoder("attr", env, {});
    AlgoConfig cfg = algo == Algo::ppo ? ppo_defaults() : algo_preset("a2c");
    cfg.n_envs = 2;
    cfg.n_steps = algo == Algo::ppo ? 64 : 5;
    cfg.batch_size = 32;
    cfg.n_epochs = 3;
    const int64_t per_iter = cfg.n_steps * cfg.n_envs, total = 4 * per_iter;

    OnPolicyTrainer full(env, *enc, cfg, 11);
    ASSERT_TRUE(full.learn(total, {}));

    OnPolicyTrainer first(env, *enc, cfg, 11);
    ASSERT_TRUE(first.learn(2 * per_iter, {}));
    const TrainerState state = first.save_state();
    const AlignedFloats params = first.policy().params();

    // A fresh trainer with the run's seed, as the checkpoint loader builds it.
    OnPolicyTrainer same(env, *enc, cfg, 11);
    same.policy().params() = params;
    same.load_state(state);
    ASSERT_TRUE(same.learn(total, {}));
    EXPECT_EQ(same.num_timesteps(), full.num_timesteps());
    EXPECT_EQ(same.policy().params(), full.policy().params()) << algo_name(algo);
    EXPECT_EQ(same.mean_episode_return(), full.mean_episode_return());
  }
}

TEST(Trainer, ThreadCountDoesNotChangeResults) {
  SignEnv env(true, 10);
  auto enc = make_observation_encoder("attr", env, {});
  AlgoConfig cfg = ppo_defaults();
  cfg.n_steps = 256;
  cfg.batch_size = 128;
  OnPolicyTrainer one(env, *enc, cfg, 5, 1), two(env, *enc, cfg, 5, 2), three(env, *enc, cfg, 5, 3);
  ASSERT_TRUE(one.learn(512, {}));
  ASSERT_TRUE(two.learn(512, {}));
  ASSERT_TRUE(three.learn(512, {}));
  EXPECT_EQ(one.policy().params(), two.policy().params());
  EXPECT_EQ(one.policy().params(), three.policy().params());
}

TEST(Trainer, CancelStopsEarly) {
  SignEnv env(true, 10);
  auto enc = make_observation_encoder("attr", env, {});
  OnPolicyTrainer t(env, *enc, ppo_defaults(), 5);
  std::atomic<bool> cancel{true};
  EXPECT_FALSE(t.learn(100000, {}, {}, &cancel));
  EXPECT_EQ(t.num_timesteps(), 0);
}

}  // namespace
}  // namespace gwrl::rl
