// Policy checkpoint (de)serialisation: JSON metadata + named tensors in an nn checkpoint.
#include "rl/policy_checkpoint.h"

#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "nn/checkpoint.h"

namespace gwrl::rl {
namespace {

using nlohmann::json;
constexpr const char* kKind = "gwrl-policy";
constexpr int kVersion = 1;

nn::Tensor to_tensor(const float* data, size_t n, nn::Shape shape) {
  nn::Storage s(data, data + n);
  return nn::Tensor::from_storage(std::move(shape), std::move(s));
}

const nn::Tensor& need(const nn::Checkpoint& c, const std::string& path, const std::string& name,
                       size_t numel) {
  const nn::Tensor* t = c.find(name);
  if (!t)
    throw std::runtime_error("policy checkpoint " + path + ": tensor '" + name + "' is missing");
  if (static_cast<size_t>(t->numel()) != numel)
    throw std::runtime_error("policy checkpoint " + path + ": tensor '" + name + "' has " +
                             std::to_string(t->numel()) + " values, expected " +
                             std::to_string(numel));
  return *t;
}

}  // namespace

void save_policy_checkpoint(const std::string& path, const PolicyCheckpoint& ckpt) {
  if (!ckpt.policy) throw std::invalid_argument("save_policy_checkpoint: no policy");
  const ActorCriticPolicy& p = *ckpt.policy;
  json meta{{"kind", kKind},
            {"version", kVersion},
            {"env", ckpt.env},
            {"repr", ckpt.repr},
            {"models", {{"vae", ckpt.models.vae}, {"model", ckpt.models.model}}},
            {"obs_dim", p.obs_dim()},
            {"action_space",
             {{"discrete", p.action_space().discrete},
              {"n", p.action_space().n},
              {"low", p.action_space().low},
              {"high", p.action_space().high}}},
            {"config", algo_config_to_json(ckpt.config)},
            {"seed", ckpt.seed},
            {"num_timesteps", ckpt.num_timesteps},
            {"total_steps", ckpt.total_steps}};
  nn::Checkpoint c;
  for (const auto& info : p.param_info())
    c.add("policy." + info.name, to_tensor(p.params().data() + info.offset, info.size, info.shape));
  if (ckpt.trainer) {
    const TrainerState& s = *ckpt.trainer;
    json slots = json::array();
    for (size_t i = 0; i < s.slots.size(); ++i) {
      const auto& sl = s.slots[i];
      slots.push_back({{"episodes_started", sl.episodes_started},
                       {"episode_seed", sl.episode_seed},
                       {"episode_return", sl.episode_return},
                       {"episode_length", sl.episode_length},
                       {"episode_start", sl.episode_start}});
      c.add("trainer.slot" + std::to_string(i) + ".actions",
            to_tensor(sl.actions.data(), sl.actions.size(),
                      {static_cast<int64_t>(sl.actions.size())}));
    }
    json window = json::array();
    for (const auto& e : s.episode_window) window.push_back({e.ret, e.length});
    meta["trainer"] = {
        {"num_timesteps", s.num_timesteps}, {"iteration", s.iteration}, {"n_updates", s.n_updates},
        {"opt_steps", s.opt_steps},         {"slots", slots},           {"episode_window", window}};
    c.add("trainer.opt_m",
          to_tensor(s.opt_m.data(), s.opt_m.size(), {static_cast<int64_t>(s.opt_m.size())}));
    c.add("trainer.opt_v",
          to_tensor(s.opt_v.data(), s.opt_v.size(), {static_cast<int64_t>(s.opt_v.size())}));
  }
  c.metadata = meta.dump();
  nn::save_checkpoint(path, c);
}

PolicyCheckpoint load_policy_checkpoint(const std::string& path) {
  const nn::Checkpoint c = nn::load_checkpoint(path);
  auto fail = [&](const std::string& what) -> std::runtime_error {
    return std::runtime_error("policy checkpoint " + path + ": " + what);
  };
  json meta = json::parse(c.metadata, nullptr, false);
  if (meta.is_discarded() || !meta.is_object()) throw fail("metadata is not JSON");
  if (meta.value("kind", "") != kKind)
    throw fail("not a policy checkpoint (kind '" + meta.value("kind", "") + "')");
  if (meta.value("version", 0) != kVersion)
    throw fail("format version " + std::to_string(meta.value("version", 0)) +
               ", this build reads " + std::to_string(kVersion));
  PolicyCheckpoint ck;
  try {
    ck.env = meta.at("env").get<std::string>();
    ck.repr = meta.at("repr").get<std::string>();
    ck.models.vae = meta.at("models").at("vae").get<std::string>();
    ck.models.model = meta.at("models").at("model").get<std::string>();
    ck.config = algo_config_from_json(meta.at("config"), ppo_defaults());
    ck.seed = meta.at("seed").get<uint64_t>();
    ck.num_timesteps = meta.at("num_timesteps").get<int64_t>();
    ck.total_steps = meta.at("total_steps").get<int64_t>();
    const json& as = meta.at("action_space");
    envs::ActionSpace space{as.at("discrete").get<bool>(), as.at("n").get<int>(),
                            as.at("low").get<float>(), as.at("high").get<float>()};
    Rng unused(0);
    ck.policy = std::make_shared<ActorCriticPolicy>(meta.at("obs_dim").get<int>(), space,
                                                    ck.config.policy, unused);
    for (const auto& info : ck.policy->param_info()) {
      const nn::Tensor& t = need(c, path, "policy." + info.name, info.size);
      std::memcpy(ck.policy->params().data() + info.offset, t.data(), sizeof(float) * info.size);
    }
    if (meta.contains("trainer")) {
      const json& tj = meta.at("trainer");
      TrainerState s;
      s.num_timesteps = tj.at("num_timesteps").get<int64_t>();
      s.iteration = tj.at("iteration").get<int64_t>();
      s.n_updates = tj.at("n_updates").get<int64_t>();
      s.opt_steps = tj.at("opt_steps").get<int64_t>();
      const nn::Tensor* m = c.find("trainer.opt_m");
      const nn::Tensor* v = c.find("trainer.opt_v");
      if (!m || !v) throw fail("optimiser state is missing");
      s.opt_m = m->to_vector();
      s.opt_v = v->to_vector();
      const json& slots = tj.at("slots");
      for (size_t i = 0; i < slots.size(); ++i) {
        const json& sl = slots[i];
        const nn::Tensor* a = c.find("trainer.slot" + std::to_string(i) + ".actions");
        if (!a) throw fail("actions of environment " + std::to_string(i) + " are missing");
        s.slots.push_back({sl.at("episodes_started").get<uint64_t>(),
                           sl.at("episode_seed").get<uint64_t>(), a->to_vector(),
                           sl.at("episode_return").get<double>(),
                           sl.at("episode_length").get<int>(), sl.at("episode_start").get<bool>()});
      }
      for (const auto& e : tj.at("episode_window"))
        s.episode_window.push_back({e.at(0).get<double>(), e.at(1).get<int>()});
      ck.trainer = std::move(s);
    }
  } catch (const json::exception& e) {
    throw fail(std::string("bad metadata: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw fail(e.what());
  }
  return ck;
}

}  // namespace gwrl::rl
