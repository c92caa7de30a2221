// RL config parsing, bootstrap intervals, evaluation and random baseline, policy
// checkpoints, and resuming train_policy from its checkpoint file.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "common/temp_dir.h"
#include "envs/simple_shapes.h"
#include "rl/bootstrap.h"
#include "rl/episode_trace.h"
#include "rl/evaluation.h"
#include "rl/policy_checkpoint.h"
#include "rl/rl_config.h"
#include "rl/rl_settings.h"
#include "rl/toy_env.h"
#include "rl/train.h"

namespace gwrl::rl {
namespace {

using nlohmann::json;
using testing::SignEnv;

std::string error_of(const nlohmann::json& j) {
  try {
    algo_config_from_json(j, ppo_defaults());
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(RlConfig, PresetsMatchSb3AndTheAuthors) {
  const AlgoConfig ppo = ppo_defaults(), a2c = algo_preset("a2c"), au = authors_ppo();
  EXPECT_EQ(ppo.n_steps, 2048);
  EXPECT_EQ(ppo.batch_size, 64);
  EXPECT_EQ(ppo.n_epochs, 10);
  EXPECT_DOUBLE_EQ(ppo.learning_rate, 3e-4);
  EXPECT_DOUBLE_EQ(ppo.gae_lambda, 0.95);
  EXPECT_DOUBLE_EQ(ppo.adam_eps, 1e-5);
  EXPECT_EQ(a2c.n_steps, 5);
  EXPECT_DOUBLE_EQ(a2c.learning_rate, 7e-4);
  EXPECT_DOUBLE_EQ(a2c.gae_lambda, 1.0);
  EXPECT_EQ(a2c.optimizer, "rmsprop");
  EXPECT_FALSE(a2c.normalize_advantage);
  EXPECT_EQ(au.n_steps, 4096);
  EXPECT_EQ(au.batch_size, 128);
  EXPECT_DOUBLE_EQ(au.gamma, 0.9);
}

TEST(RlConfig, JsonRoundTripAndErrorsNameTheField) {
  AlgoConfig c = authors_ppo();
  c.ent_coef = 0.01;
  c.policy.pi_hidden = {32};
  const AlgoConfig back = algo_config_from_json(algo_config_to_json(c), AlgoConfig{});
  EXPECT_EQ(algo_config_to_json(back), algo_config_to_json(c));
  EXPECT_EQ(error_of({{"gama", 0.9}}).rfind("rl config.gama: unknown field (expected one of", 0),
            0u);
  EXPECT_EQ(error_of({{"gamma", "high"}}), "rl config.gamma: must be a number (got \"high\")");
  EXPECT_EQ(error_of({{"gamma", 1.5}}), "rl config.gamma: must be in [0, 1] (got 1.5)");
  EXPECT_EQ(error_of({{"n_steps", 2.5}}), "rl config.n_steps: must be an integer (got 2.5)");
  EXPECT_EQ(error_of({{"optimizer", "sgd"}}),
            "rl config.optimizer: must be one of adam, rmsprop (got \"sgd\")");
  EXPECT_EQ(error_of({{"algo", "dqn"}}), "rl config.algo: must be one of ppo, a2c (got \"dqn\")");
  EXPECT_EQ(error_of({{"ortho_init", 1}}), "rl config.ortho_init: must be true or false (got 1)");
  EXPECT_EQ(error_of({{"pi_hidden", {64, 0}}}),
            "rl config.pi_hidden[1]: must be in [1, 65536] (got 0)");
  EXPECT_EQ(error_of({{"pi_hidden", json::array()}}),
            "rl config.pi_hidden: must be a non-empty list of integers (got [])");
  EXPECT_EQ(error_of({{"n_steps", 1}, {"n_envs", 1}}),
            "rl config.n_steps: n_steps * n_envs must be > 1 for PPO (advantage normalisation)");
  // Policy checkpoints written before the fields took the table's names still read.
  EXPECT_DOUBLE_EQ(algo_config_from_json({{"learning_rate", 1e-3}}, ppo_defaults()).learning_rate,
                   1e-3);
  AlgoConfig o = ppo_defaults();
  apply_override(o, "gamma=0.5");
  apply_override(o, "lr_schedule=linear");
  apply_override(o, "ortho_init=false");
  apply_override(o, "pi_hidden=32,16");
  apply_override(o, "learning_rate=1e-3");
  EXPECT_DOUBLE_EQ(o.gamma, 0.5);
  EXPECT_EQ(o.lr_schedule, "linear");
  EXPECT_FALSE(o.policy.ortho_init);
  EXPECT_EQ(o.policy.pi_hidden, (std::vector<int>{32, 16}));
  EXPECT_DOUBLE_EQ(o.learning_rate, 1e-3);
  EXPECT_THROW(apply_override(o, "gamma"), std::invalid_argument);
  try {
    apply_override(o, "lr_schedule=step");
    ADD_FAILURE() << "lr_schedule=step accepted";
  } catch (const SettingError& e) {
    EXPECT_STREQ(e.what(), "--set.lr_schedule: must be one of constant, linear (got \"step\")");
  }
}

// Each preset is a set of overrides over the table's defaults (SB3's PPO), and the policy
// stages' tables take their algorithm's defaults from it.
TEST(RlConfig, PresetsAreOverridesOverTheTable) {
  EXPECT_EQ(
      algo_config_to_json(ppo_defaults()),
      algo_config_to_json(algo_config_from_json(rl_settings().defaults_json(""), AlgoConfig{})));
  EXPECT_EQ(a2c_settings().find("lr")->default_value, 7e-4);
  EXPECT_EQ(a2c_settings().find("n_steps")->default_value, 5);
  EXPECT_EQ(ppo_settings().find("n_steps")->default_value, 2048);
  EXPECT_EQ(a2c_settings().find("batch_size"), nullptr);
  EXPECT_THROW(algo_preset("dqn"), std::invalid_argument);
}

// The configs have no defaults of their own: ppo_defaults() is the table's, field by field;
// a value-initialised config is refused.
TEST(RlConfig, DefaultsAreTheTable) {
  auto d = [](const char* name) { return rl_settings().find(name)->default_json(""); };
  const AlgoConfig c = ppo_defaults();
  EXPECT_EQ(algo_name(c.algo), d("algo"));
  EXPECT_EQ(c.n_envs, d("n_envs"));
  EXPECT_EQ(c.n_steps, d("n_steps"));
  EXPECT_EQ(c.batch_size, d("batch_size"));
  EXPECT_EQ(c.n_epochs, d("epochs"));
  EXPECT_EQ(c.learning_rate, d("lr"));
  EXPECT_EQ(c.lr_schedule, d("lr_schedule"));
  EXPECT_EQ(c.gamma, d("gamma"));
  EXPECT_EQ(c.gae_lambda, d("gae_lambda"));
  EXPECT_EQ(c.clip_range, d("clip"));
  EXPECT_EQ(c.normalize_advantage, d("normalize_advantage"));
  EXPECT_EQ(c.ent_coef, d("ent_coef"));
  EXPECT_EQ(c.vf_coef, d("vf_coef"));
  EXPECT_EQ(c.max_grad_norm, d("max_grad_norm"));
  EXPECT_EQ(c.target_kl, d("target_kl"));
  EXPECT_EQ(c.optimizer, d("optimizer"));
  EXPECT_EQ(c.adam_beta1, d("adam_beta1"));
  EXPECT_EQ(c.adam_beta2, d("adam_beta2"));
  EXPECT_EQ(c.adam_eps, d("adam_eps"));
  EXPECT_EQ(c.rms_alpha, d("rms_alpha"));
  EXPECT_EQ(c.rms_eps, d("rms_eps"));
  EXPECT_EQ(c.stats_window, d("stats_window"));
  const PolicyConfig p = ppo_defaults().policy;
  EXPECT_EQ(nlohmann::json(p.pi_hidden), d("pi_hidden"));
  EXPECT_EQ(nlohmann::json(p.vf_hidden), d("vf_hidden"));
  EXPECT_EQ(p.ortho_init, d("ortho_init"));
  EXPECT_EQ(p.log_std_init, d("log_std_init"));
  EXPECT_THROW(AlgoConfig{}.validate(), SettingError);
}

TEST(Bootstrap, IntervalContainsTheMeanAndShrinksWithAgreement) {
  Rng rng(1);
  const ConfidenceInterval wide = bootstrap_ci({1, 5, 9, 2, 8}, 10000, 0.95, rng);
  EXPECT_NEAR(wide.mean, 5.0, 1e-12);
  EXPECT_LT(wide.low, 5.0);
  EXPECT_GT(wide.high, 5.0);
  EXPECT_GE(wide.low, 1.0);
  EXPECT_LE(wide.high, 9.0);
  const ConfidenceInterval tight = bootstrap_ci({4.9, 5.0, 5.1, 5.0, 5.0}, 10000, 0.95, rng);
  EXPECT_LT(tight.high - tight.low, 0.25);
  const ConfidenceInterval one = bootstrap_ci({3.0}, 100, 0.95, rng);
  EXPECT_EQ(one.low, 3.0);
  EXPECT_EQ(one.high, 3.0);
  EXPECT_THROW(bootstrap_ci({}, 100, 0.95, rng), std::invalid_argument);
  // Same seed, same interval.
  Rng a(7), b(7);
  EXPECT_EQ(bootstrap_ci({1, 2, 3}, 500, 0.9, a).low, bootstrap_ci({1, 2, 3}, 500, 0.9, b).low);
}

TEST(Evaluation, RandomBaselineAndPolicyOnTheSameEpisodes) {
  SignEnv env(true, 10);
  EvalOptions o;
  o.episodes = 400;
  o.seed = 3;
  const EvalResult r = random_policy_return(env, o);
  EXPECT_NEAR(r.mean_return, 5.0, 0.4);  // half the actions are right
  EXPECT_EQ(r.mean_length, 10.0);
  // Batching does not change results.
  EvalOptions o1 = o;
  o1.parallel_episodes = 1;
  EXPECT_EQ(random_policy_return(env, o1).returns, r.returns);

  Rng rng(0);
  ActorCriticPolicy p(2, env.action_space(), ppo_defaults().policy, rng);
  auto enc = make_observation_encoder("attr", env, {});
  EvalOptions d = o;
  d.deterministic = true;
  const EvalResult a = evaluate_policy(p, env, *enc, d);
  d.parallel_episodes = 7;
  EXPECT_EQ(evaluate_policy(p, env, *enc, d).returns, a.returns);
  EXPECT_EQ(a.returns.size(), 400u);
}

// A trace leaves the results as they are and holds every step: its rewards sum to each
// episode's return, and its read features are the attribute the policy saw.
TEST(Evaluation, TraceRecordsEveryStepWithoutChangingResults) {
  SignEnv env(true, 6);
  Rng rng(0);
  ActorCriticPolicy p(2, env.action_space(), ppo_defaults().policy, rng);
  auto enc = make_observation_encoder("attr", env, {});
  EvalOptions o;
  o.episodes = 9;
  o.seed = 5;
  o.parallel_episodes = 4;
  const EvalResult plain = evaluate_policy(p, env, *enc, o);
  std::ostringstream csv;
  EpisodeTrace trace(csv, env, p, nullptr, "pi");
  trace.write_header();
  o.on_step = [&](const StepRecord& r) { trace.record(r); };
  const EvalResult traced = evaluate_policy(p, env, *enc, o);
  EXPECT_EQ(traced.returns, plain.returns);

  std::istringstream in(csv.str());
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "policy,episode,step,x,t,object_visible,action_0,reward,terminated,truncated,"
            "read_0,read_1,mean_action_read_0");
  std::vector<double> sums(9, 0.0);
  int rows = 0;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    ASSERT_EQ(f.size(), 13u);
    EXPECT_EQ(f[0], "pi");
    EXPECT_FLOAT_EQ(std::stof(f[10]), std::stof(f[3]));  // read_0: the attribute x
    sums[size_t(std::stoi(f[1]))] += std::stod(f[7]);
    ++rows;
  }
  int steps = 0;
  for (int l : plain.lengths) steps += l;
  EXPECT_EQ(rows, steps);
  for (size_t e = 0; e < sums.size(); ++e) EXPECT_NEAR(sums[e], plain.returns[e], 1e-4);
}

TEST(LiveEpisode, StepsFrameByFrameUntilTheTimeLimit) {
  SignEnv env(true, 4);
  Rng rng(0);
  ActorCriticPolicy p(2, env.action_space(), ppo_defaults().policy, rng);
  auto enc = make_observation_encoder("attr", env, {});
  LiveEpisode live(p, env, *enc, 5, false);
  EXPECT_EQ(live.frame().step, 0);
  EXPECT_FALSE(live.frame().image.empty());
  double sum = 0;
  while (!live.done()) {
    const EpisodeFrame& f = live.step();
    sum += f.reward;
    EXPECT_EQ(f.action.size(), 1u);
    EXPECT_NEAR(f.episode_return, sum, 1e-9);
  }
  EXPECT_EQ(live.frame().step, 4);
  EXPECT_TRUE(live.frame().truncated);
  EXPECT_THROW(live.step(), std::logic_error);
}

// PPO on the sign task in iterations of 128 steps (2 environments x 64), for the
// checkpoint tests: a straight run, and runs through a checkpoint file.
struct SignRun {
  SignEnv env{false, 7};
  std::unique_ptr<ObservationEncoder> enc = make_observation_encoder("attr", env, {});
  AlgoConfig cfg = [] {
    AlgoConfig c = ppo_defaults();
    c.n_steps = 64;
    c.n_envs = 2;
    c.batch_size = 32;
    c.n_epochs = 2;
    return c;
  }();
  TrainResult train(const TrainOptions& o) { return train_policy(env, *enc, cfg, o); }
  // `steps` from seed 4, with the checkpoint file `path` (none if empty), resumed from it.
  static TrainOptions options(int64_t steps, const std::string& path = "", bool resume = false) {
    TrainOptions o;
    o.seed = 4;
    o.total_steps = steps;
    o.checkpoint_path = path;
    o.resume = resume;
    return o;
  }
};

TEST(PolicyCheckpoint, RoundTripAndResumeThroughTheFile) {
  const gwrl::test::TempDir temp("rl_ckpt");
  const std::string path = temp.str() + "/p.ckpt";
  SignRun run;
  const TrainResult uninterrupted = run.train(SignRun::options(4 * 128));
  run.train(SignRun::options(2 * 128, path));
  const PolicyCheckpoint saved = load_policy_checkpoint(path);
  EXPECT_EQ(saved.env, "sign");
  EXPECT_EQ(saved.repr, "attr");
  EXPECT_EQ(saved.num_timesteps, 256);
  ASSERT_TRUE(saved.trainer.has_value());
  EXPECT_EQ(saved.trainer->slots.size(), 2u);

  const TrainResult resumed = run.train(SignRun::options(4 * 128, path, true));
  EXPECT_TRUE(resumed.resumed);
  EXPECT_EQ(resumed.checkpoint.policy->params(), uninterrupted.checkpoint.policy->params());

  // Another seed or config may not resume this file.
  TrainOptions other = SignRun::options(4 * 128, path, true);
  other.seed = 5;
  EXPECT_THROW(run.train(other), std::invalid_argument);
}

// A cancel is honoured at the end of the iteration it came in, with a checkpoint there
// (no periodic one is due): resumed, the run ends as the uninterrupted one.
TEST(PolicyCheckpoint, ACancelledRunCheckpointsItsLastIterationAndResumesExactly) {
  const gwrl::test::TempDir temp("rl_ckpt_cancel");
  const std::string path = temp.str() + "/p.ckpt";
  SignRun run;
  const TrainResult uninterrupted = run.train(SignRun::options(5 * 128));
  TrainOptions first = SignRun::options(5 * 128, path);
  std::atomic<bool> cancel{false};
  first.cancel = &cancel;
  first.metrics = [&](int64_t step, std::string_view, double) {
    if (step > 2 * 128) cancel = true;  // during the third iteration
  };
  EXPECT_FALSE(run.train(first).completed);
  EXPECT_EQ(load_policy_checkpoint(path).num_timesteps, 3 * 128);

  const TrainResult resumed = run.train(SignRun::options(5 * 128, path, true));
  EXPECT_TRUE(resumed.resumed);
  EXPECT_EQ(resumed.checkpoint.policy->params(), uninterrupted.checkpoint.policy->params());
}

TEST(PolicyCheckpoint, RejectsOtherFiles) {
  EXPECT_THROW(load_policy_checkpoint("/nonexistent/p.ckpt"), std::runtime_error);
}

// The chance level of the Simple Shapes task, the baseline every normalised return subtracts.
TEST(Evaluation, SimpleShapesRandomPolicyReturn) {
  envs::SimpleShapesEnv env;
  EvalOptions o;
  o.episodes = 500;
  const EvalResult r = random_policy_return(env, o);
  EXPECT_EQ(r.returns.size(), 500u);
  EXPECT_EQ(random_policy_return(env, o).mean_return, r.mean_return);  // deterministic
  EvalOptions other = o;
  other.seed = 1;
  EXPECT_NE(random_policy_return(env, other).mean_return, r.mean_return);
  // docs/design.md section 2: about -2244 per episode with SB3 on the authors' task;
  // episodes almost never terminate, so they last the full 100 steps.
  EXPECT_GT(r.mean_return, -2500);
  EXPECT_LT(r.mean_return, -2000);
  EXPECT_GT(r.mean_length, 99);
}

}  // namespace
}  // namespace gwrl::rl
