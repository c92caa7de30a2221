// `gwrl eval`: evaluates trained policies (one per seed) on an observation representation,
// possibly another modality of the same model (zero-shot transfer), against the uniformly
// random policy on the same episodes; prints per-seed rows and a bootstrap interval.
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "envs/env.h"
#include "nn/threads.h"
#include "rl/bootstrap.h"
#include "rl/episode_trace.h"
#include "rl/evaluation.h"
#include "rl/observation.h"
#include "rl/policy_checkpoint.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

int run_eval(const std::vector<std::string>& args) {
  ArgParser p("gwrl eval", "evaluate policies (normalised return, bootstrap CI over seeds)");
  p.option("policy", "", "policy checkpoint(s), comma-separated (one per seed)", true)
      .option("obs", "", "observation to evaluate on (default: the one trained on)")
      .option("episodes", "1000", "episodes per policy (the authors used 1000)")
      .option("seed", "0", "seed of the evaluation episodes (the same for every policy)")
      .option("vae", "", "image VAE checkpoint (default: the one the policy was trained with)")
      .option("model", "", "multimodal model checkpoint (default: the policy's)")
      .option("resamples", "10000", "bootstrap resamples")
      .option("confidence", "0.95", "bootstrap confidence level")
      .option("parallel", "64", "episodes stepped together (speed only)")
      .option("threads", "1", "threads of the observation encoders (nn kernels)")
      .option("trace", "",
              "write every step of every episode to this CSV file (rl/episode_trace.h)")
      .flag("deterministic", "argmax / mean actions instead of sampling")
      .flag("json", "print JSON instead of a table");
  if (!p.parse(args)) return 0;
  nn::set_num_threads(static_cast<int>(p.get_int("threads")));
  const std::vector<std::string> paths = split_list(p.get("policy"));
  if (paths.empty()) throw UsageError("gwrl eval: --policy needs at least one checkpoint");
  rl::EvalOptions eo;
  eo.episodes = static_cast<int>(p.get_int("episodes"));
  eo.seed = static_cast<uint64_t>(p.get_int("seed"));
  eo.deterministic = p.get_flag("deterministic");
  eo.parallel_episodes = static_cast<int>(p.get_int("parallel"));
  if (eo.episodes < 1) throw UsageError("gwrl eval: --episodes must be >= 1");
  const bool json_out = p.get_flag("json");
  std::ofstream trace_file;
  if (p.given("trace")) {
    trace_file.open(p.get("trace"));
    if (!trace_file) throw std::runtime_error("gwrl eval: cannot write " + p.get("trace"));
  }

  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> normalised;
  std::string env_name, eval_repr, trained_repr;
  double random_mean = 0;
  bool have_random = false;
  for (const auto& path : paths) {
    const rl::PolicyCheckpoint ck = rl::load_policy_checkpoint(path);
    if (!env_name.empty() && ck.env != env_name)
      throw std::runtime_error("policies of different environments: " + env_name + ", " + ck.env);
    env_name = ck.env;
    trained_repr = ck.repr;
    const std::string repr = p.given("obs") ? p.get("obs") : ck.repr;
    if (!rl::same_representation_space(rl::parse_repr(ck.repr), rl::parse_repr(repr)))
      throw UsageError("gwrl eval: " + path + " was trained on '" + ck.repr +
                       "'; it can be evaluated on that or on the other modality of the same "
                       "multimodal model, not on '" +
                       repr + "'");
    eval_repr = repr;
    rl::ModelPaths models = ck.models;
    if (p.given("vae")) models.vae = p.get("vae");
    if (p.given("model")) models.model = p.get("model");
    const auto env = envs::make_env(ck.env);
    const auto loaded = rl::load_models(repr, *env, models);
    auto encoder = rl::make_observation_encoder_on(repr, *env, loaded);
    if (!have_random) {
      random_mean = rl::random_policy_return(*env, eo).mean_return;
      have_random = true;
    }
    std::unique_ptr<rl::ObservationEncoder> other;
    std::unique_ptr<rl::EpisodeTrace> trace;
    rl::EvalOptions policy_eo = eo;
    if (trace_file.is_open()) {
      const rl::ReprSpec spec = rl::parse_repr(repr);
      if (!spec.unimodal())
        other = rl::make_observation_encoder_on(
            rl::acting_repr(repr, rl::other_modality(spec.modality)), *env, loaded);
      trace = std::make_unique<rl::EpisodeTrace>(trace_file, *env, *ck.policy, other.get(), path);
      if (&path == &paths.front()) trace->write_header();
      policy_eo.on_step = [&](const rl::StepRecord& r) { trace->record(r); };
    }
    const rl::NormalisedEval n =
        rl::evaluate_normalised(*ck.policy, *env, *encoder, policy_eo, random_mean);
    const rl::EvalResult& r = n.eval;
    const double norm = n.normalised_return;
    normalised.push_back(norm);
    rows.push_back({{"policy", path},
                    {"seed", ck.seed},
                    {"trained_on", ck.repr},
                    {"evaluated_on", repr},
                    {"trained_steps", ck.num_timesteps},
                    {"mean_return", r.mean_return},
                    {"std_return", r.std_return},
                    {"mean_length", r.mean_length},
                    {"terminated_fraction", r.terminated_fraction},
                    {"random_mean_return", random_mean},
                    {"normalised_return", norm}});
    if (!json_out)
      std::printf(
          "%-40s seed %3llu  %s -> %s  return %9.1f (sd %7.1f)  random %9.1f  normalised %9.1f\n",
          path.c_str(), static_cast<unsigned long long>(ck.seed), ck.repr.c_str(), repr.c_str(),
          r.mean_return, r.std_return, random_mean, norm);
  }
  Rng rng(mix_seed(eo.seed, 0x626f6f74));
  const rl::ConfidenceInterval ci = rl::bootstrap_ci(
      normalised, static_cast<int>(p.get_int("resamples")), p.get_double("confidence"), rng);
  if (json_out) {
    std::printf("%s\n", nlohmann::json{{"env", env_name},
                                       {"trained_on", trained_repr},
                                       {"evaluated_on", eval_repr},
                                       {"episodes", eo.episodes},
                                       {"deterministic", eo.deterministic},
                                       {"seed", eo.seed},
                                       {"random_mean_return", random_mean},
                                       {"per_policy", rows},
                                       {"normalised_mean", ci.mean},
                                       {"ci_low", ci.low},
                                       {"ci_high", ci.high},
                                       {"confidence", p.get_double("confidence")}}
                            .dump(2)
                            .c_str());
  } else {
    std::printf("normalised return over %zu policies: %.1f  [%.1f, %.1f] (%.0f%% bootstrap CI)\n",
                normalised.size(), ci.mean, ci.low, ci.high, 100 * p.get_double("confidence"));
  }
  return 0;
}

const CommandRegistrar kEval{
    {"eval", "evaluate policies: normalised return and bootstrap CI over seeds", run_eval}};

}  // namespace
}  // namespace gwrl::cli
