// Stage expansion of a small config: the expected stages, inputs before their users,
// stable hashes, and a changed setting re-hashing exactly the stages downstream of it;
// and the presets' one planned overlap (quick inside standard).
#include "experiment/stages.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "envs/assets.h"
#include "experiment/config.h"
#include "experiment/presets.h"
#include "store/sha256.h"

using namespace gwrl::experiment;
using nlohmann::json;

namespace {

json small() {
  return json::parse(R"({
    "environments": {"simple-shapes": {"algorithms": ["ppo"]}},
    "regimes": ["full", "low"],
    "representations": ["attr", "v", "gw", "avae"],
    "train_modalities": ["attr", "v"],
    "seeds": [0, 1],
    "eval_episodes": 5
  })");
}

std::map<std::string, StageSpec> by_key(const std::vector<StageSpec>& v) {
  std::map<std::string, StageSpec> m;
  for (const auto& s : v) m[s.key] = s;
  return m;
}

// Every stage comes after its inputs.
void expect_inputs_first(const std::vector<StageSpec>& stages) {
  std::set<std::string> seen;
  for (const auto& s : stages) {
    for (const auto& [role, dep] : s.deps)
      EXPECT_TRUE(seen.count(dep)) << s.key << " before " << dep;
    seen.insert(s.key);
  }
}

}  // namespace

TEST(Stages, ExpandsTheExpectedDag) {
  const auto stages = expand_stages(parse_config(small()));
  std::map<std::string, int> kinds;
  for (const auto& s : stages) kinds[s.kind]++;
  EXPECT_EQ(kinds["dataset"], 1);  // both regimes share the items
  EXPECT_EQ(kinds["vae"], 1);
  EXPECT_EQ(kinds["random"], 1);
  EXPECT_EQ(kinds["gw"], 2);    // gw x {full, low}
  EXPECT_EQ(kinds["avae"], 2);  // avae x {full, low}
  // unimodal: (attr, v) x 2 seeds; multimodal: (gw, avae) x 2 regimes x 2 modalities x 2 seeds
  EXPECT_EQ(kinds["policy"], 4 + 16);
  EXPECT_EQ(kinds["eval"], 20);
  EXPECT_EQ(kinds["report"], 1);

  auto m = by_key(stages);
  const auto& p = m.at("policy/simple-shapes/gw/low/v/ppo/s1");
  EXPECT_EQ(p.deps.at("model"), "gw/simple-shapes/gw/low");
  EXPECT_EQ(p.deps.at("vae"), "vae/simple-shapes");
  EXPECT_EQ(m.at("gw/simple-shapes/gw/low").deps.at("dataset"), "dataset/simple-shapes");
  EXPECT_EQ(m.at("vae/simple-shapes").deps.at("dataset"), "dataset/simple-shapes");
  EXPECT_EQ(m.at("gw/simple-shapes/gw/full").config.at("coefficients"), json({1.0, 0.1, 5.0, 5.0}));
  EXPECT_EQ(m.at("gw/simple-shapes/gw/low").config.at("coefficients"), json({1.0, 0.1, 5.0, 5.0}));
  EXPECT_DOUBLE_EQ(m.at("gw/simple-shapes/gw/low").config.at("paired_fraction").get<double>(),
                   0.01);
  const auto& e = m.at("eval/simple-shapes/avae/full/attr/ppo/s0");
  EXPECT_EQ(e.config.at("test_modalities"), json({"attr", "v"}));
  EXPECT_EQ(e.deps.at("policy"), "policy/simple-shapes/avae/full/attr/ppo/s0");
  EXPECT_EQ(e.deps.count("vae"), 0u);  // AVAE encodes raw images itself
  EXPECT_EQ(m.at("eval/simple-shapes/v/all/v/ppo/s0").config.at("test_modalities"), json({"v"}));
  EXPECT_EQ(m.at("report").deps.size(), 20u);

  // Every stage comes after its inputs; keys and hashes are unique.
  expect_inputs_first(stages);
  std::set<std::string> keys, hashes;
  for (const auto& s : stages) {
    keys.insert(s.key);
    hashes.insert(s.hash);
  }
  EXPECT_EQ(keys.size(), stages.size());
  EXPECT_EQ(hashes.size(), stages.size());
}

// models_per_seed: a GW and an AVAE per regime and policy seed, seeded with it, each
// policy on its own seed's; seed 0's is the shared model of seed 0 (same hash), and
// nothing else changes.
TEST(Stages, ModelsPerSeedGiveEachPolicySeedItsOwnModel) {
  json j = small();
  j["seeds"] = json{0, 1, 2};
  const auto shared = by_key(expand_stages(parse_config(j)));
  j["models_per_seed"] = true;
  const auto stages = expand_stages(parse_config(j));
  const auto m = by_key(stages);
  std::map<std::string, int> kinds;
  for (const auto& s : stages) kinds[s.kind]++;
  EXPECT_EQ(kinds["gw"], 2 * 3);  // {full, low} x 3 seeds
  EXPECT_EQ(kinds["avae"], 2 * 3);
  EXPECT_EQ(kinds["vae"], 1);  // the VAE and the dataset stay shared
  EXPECT_EQ(kinds["policy"], 2 * 3 + 2 * 2 * 2 * 3);
  for (int seed : {0, 1, 2}) {
    const std::string s = "/s" + std::to_string(seed);
    EXPECT_EQ(m.at("gw/simple-shapes/gw/low" + s).config.at("seed"), seed);
    EXPECT_EQ(m.at("avae/simple-shapes/full" + s).config.at("seed"), seed);
    EXPECT_EQ(m.at("policy/simple-shapes/gw/low/v/ppo" + s).deps.at("model"),
              "gw/simple-shapes/gw/low" + s);
    EXPECT_EQ(m.at("eval/simple-shapes/avae/full/attr/ppo" + s).deps.at("model"),
              "avae/simple-shapes/full" + s);
  }
  EXPECT_EQ(m.at("gw/simple-shapes/gw/full/s0").hash, shared.at("gw/simple-shapes/gw/full").hash);
  EXPECT_NE(m.at("gw/simple-shapes/gw/full/s1").hash, shared.at("gw/simple-shapes/gw/full").hash);
  EXPECT_EQ(m.at("policy/simple-shapes/attr/all/attr/ppo/s1").hash,
            shared.at("policy/simple-shapes/attr/all/attr/ppo/s1").hash);
  EXPECT_EQ(m.at("policy/simple-shapes/gw/full/v/ppo/s0").hash,
            shared.at("policy/simple-shapes/gw/full/v/ppo/s0").hash);
  EXPECT_EQ(m.at("report").deps.size(), shared.at("report").deps.size());
  expect_inputs_first(stages);
  EXPECT_EQ(parse_config(j).to_json().at("models_per_seed"), true);
  EXPECT_FALSE(parse_config(small()).to_json().contains("models_per_seed"));
}

TEST(Stages, HashesAreStableAndPropagate) {
  const auto a = by_key(expand_stages(parse_config(small())));
  const auto b = by_key(expand_stages(parse_config(small())));
  for (const auto& [k, s] : a) EXPECT_EQ(s.hash, b.at(k).hash) << k;

  auto changed = small();
  changed["environments"]["simple-shapes"]["gw"] = {{"steps", 123}};
  const auto c = by_key(expand_stages(parse_config(changed)));
  EXPECT_EQ(a.at("vae/simple-shapes").hash, c.at("vae/simple-shapes").hash);
  EXPECT_EQ(a.at("avae/simple-shapes/low").hash, c.at("avae/simple-shapes/low").hash);
  EXPECT_NE(a.at("gw/simple-shapes/gw/low").hash, c.at("gw/simple-shapes/gw/low").hash);
  EXPECT_NE(a.at("policy/simple-shapes/gw/low/v/ppo/s1").hash,
            c.at("policy/simple-shapes/gw/low/v/ppo/s1").hash);
  EXPECT_NE(a.at("eval/simple-shapes/gw/low/v/ppo/s1").hash,
            c.at("eval/simple-shapes/gw/low/v/ppo/s1").hash);
  EXPECT_EQ(a.at("policy/simple-shapes/avae/low/v/ppo/s1").hash,
            c.at("policy/simple-shapes/avae/low/v/ppo/s1").hash);
  EXPECT_EQ(a.at("policy/simple-shapes/attr/all/attr/ppo/s0").hash,
            c.at("policy/simple-shapes/attr/all/attr/ppo/s0").hash);
  EXPECT_NE(a.at("report").hash, c.at("report").hash);

  // The experiment's name is not part of any stage: renaming reuses everything.
  auto renamed = small();
  renamed["name"] = "other";
  const auto r = by_key(expand_stages(parse_config(renamed)));
  for (const auto& [k, s] : a) EXPECT_EQ(s.hash, r.at(k).hash) << k;
}

TEST(Stages, CycleWeightsReachOnlyTheFullGwOfTheirRegime) {
  auto base = small();
  base["representations"] = {"attr", "v", "gw", "gw_nocycle", "clip", "avae"};
  auto changed = base;
  changed["environments"]["simple-shapes"]["gw"] = {{"cycles_low", 10}};
  const auto a = by_key(expand_stages(parse_config(base)));
  const auto c = by_key(expand_stages(parse_config(changed)));
  EXPECT_EQ(c.at("gw/simple-shapes/gw/low").config.at("coefficients"),
            json({1.0, 0.1, 10.0, 10.0}));
  EXPECT_EQ(c.at("gw/simple-shapes/gw/low").config.count("cycles_low"), 0u);
  EXPECT_NE(a.at("gw/simple-shapes/gw/low").hash, c.at("gw/simple-shapes/gw/low").hash);
  for (const char* key : {"gw/simple-shapes/gw/full", "gw/simple-shapes/gw_nocycle/low",
                          "gw/simple-shapes/clip/low", "avae/simple-shapes/low"})
    EXPECT_EQ(a.at(key).hash, c.at(key).hash) << key;
  EXPECT_EQ(c.at("gw/simple-shapes/gw_nocycle/low").config.at("coefficients"),
            json({1.0, 0.1, 0.0, 0.0}));

  auto factory = base;
  factory["environments"] = {{"factory", json::object()}};
  const auto f = by_key(expand_stages(parse_config(factory)));
  EXPECT_EQ(f.at("gw/factory/gw/full").config.at("coefficients"), json({1.0, 0.1, 1.0, 1.0}));
  EXPECT_EQ(f.at("gw/factory/gw/low").config.at("coefficients"), json({1.0, 0.1, 5.0, 5.0}));
}

TEST(Stages, AttrOnlyNeedsNoVae) {
  auto j = small();
  j["representations"] = {"attr", "avae"};
  const auto m = by_key(expand_stages(parse_config(j)));
  EXPECT_EQ(m.count("vae/simple-shapes"), 0u);
  EXPECT_EQ(m.count("gw/simple-shapes/gw/full"), 0u);
  EXPECT_EQ(m.count("avae/simple-shapes/full"), 1u);
}

// quick's headline rests on GWs whose transfer the standard run measured (docs/results.md),
// so its dataset, VAE, GWs and their PPO policies must stay standard's stages, hash for hash;
// only its cheaper AVAEs (and what reads them) and its report differ.
TEST(Stages, QuickIsStandardsSimpleShapesPpoButTheAvae) {
  std::set<std::string> standard_hashes;
  for (const auto& s : expand_stages(parse_config(preset_config("standard"))))
    standard_hashes.insert(s.hash);
  int shared = 0;
  for (const auto& s : expand_stages(parse_config(preset_config("quick")))) {
    const bool avae_side = s.kind == "avae" || s.key.find("/avae/") != std::string::npos;
    if (s.kind == "report") continue;
    SCOPED_TRACE(s.key);
    EXPECT_EQ(standard_hashes.count(s.hash), avae_side ? 0u : 1u);
    shared += !avae_side;
  }
  EXPECT_EQ(shared, 93);  // dataset, random, vae, 6 GWs, 28 policies, their 28 evals and robust
}

// A Factory dataset is rendered from the embedded scene (assets/factory/scene.json): its
// digest is part of the dataset stage's config, so an edited shop floor is a new dataset.
// Simple Shapes has no scene, and its dataset's config has no such field.
TEST(Stages, FactoryDatasetHashesTheScene) {
  const auto stages = by_key(expand_stages(
      parse_config(json{{"environments", {"simple-shapes", "factory"}}, {"seeds", 1}})));
  const json& factory = stages.at("dataset/factory").config;
  ASSERT_TRUE(factory.contains("assets"));
  EXPECT_EQ(factory["assets"]["factory/scene.json"],
            gwrl::store::sha256_hex(gwrl::envs::embedded_asset("factory/scene.json")));
  EXPECT_FALSE(stages.at("dataset/simple-shapes").config.contains("assets"));
}
