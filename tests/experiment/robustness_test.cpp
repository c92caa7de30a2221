// The failing-sensor side of the pipeline: the config's robustness block (defaults, grids,
// errors naming the field), its stages (one per policy, leaving every other stage's hash
// alone), its result rows (the setting column, aggregation, CSV) and its figure.
#include <gtest/gtest.h>

#include "common/result_row.h"
#include "experiment/config.h"
#include "experiment/figures.h"
#include "experiment/presets.h"
#include "experiment/results.h"
#include "experiment/robustness_figure.h"
#include "experiment/stages.h"

using namespace gwrl;
using namespace gwrl::experiment;
using nlohmann::json;

namespace {

json base() {
  return json::parse(R"({"environments": ["simple-shapes"], "representations": ["attr", "gw"],
                         "regimes": ["full"], "seeds": 2, "eval_episodes": 20})");
}

std::string error_of(const json& j) {
  try {
    parse_config(j);
    return "";
  } catch (const ConfigError& e) {
    return e.what();
  }
}

store::ResultRow row(const std::string& model, const std::string& regime, const std::string& train,
                     const std::string& sensor, double level, int seed, double norm) {
  store::ResultRow r = test::result_row(model, regime, train, train, seed, norm, -2000);
  r.sensor = sensor;
  r.level = level;
  return r;
}

}  // namespace

TEST(RobustnessConfig, DefaultsGridsAndCanonicalForm) {
  EXPECT_FALSE(parse_config(base()).robustness.enabled());
  EXPECT_FALSE(parse_config(base()).to_json().contains("robustness"));  // old hashes unchanged
  json j = base();
  j["robustness"] = json::object();
  const ExperimentConfig c = parse_config(j);
  ASSERT_TRUE(c.robustness.enabled());
  EXPECT_EQ(c.robustness.settings.size(), 6u);
  EXPECT_EQ(c.robustness.grids.at("flicker"), (std::vector<double>{0.1, 0.25, 0.5}));
  EXPECT_EQ(c.robustness.episodes, 0);
  EXPECT_EQ(parse_config(c.to_json()).canonical(), c.canonical());

  j["robustness"] = {{"settings", {"flicker"}}, {"flicker", {0.5, 0.2}}, {"episodes", 5}};
  const ExperimentConfig f = parse_config(j);
  EXPECT_EQ(f.robustness.grids.size(), 1u);
  EXPECT_EQ(f.robustness.grids.at("flicker"), (std::vector<double>{0.2, 0.5}));  // sorted
  EXPECT_EQ(f.to_json()["robustness"]["flicker"], json({0.2, 0.5}));
}

TEST(RobustnessConfig, ErrorsNameTheField) {
  auto with = [](json r) {
    json j = base();
    j["robustness"] = std::move(r);
    return error_of(j);
  };
  EXPECT_NE(with(json::array()).find("config.robustness: must be an object"), std::string::npos);
  EXPECT_NE(with({{"setings", {"flicker"}}}).find("config.robustness.setings: unknown field"),
            std::string::npos);
  EXPECT_NE(with({{"settings", {"swap"}}}).find("config.robustness.settings[0]: must be one of"),
            std::string::npos);
  EXPECT_NE(with({{"flicker", {1.5}}}).find("config.robustness.flicker[0]"), std::string::npos);
  EXPECT_NE(with({{"flicker", json::array()}}).find("non-empty list"), std::string::npos);
  EXPECT_NE(with({{"switch_steps", {2.5}}}).find("config.robustness.switch_steps[0]"),
            std::string::npos);
  EXPECT_NE(with({{"noise", {0.1, 0.1}}}).find("listed twice"), std::string::npos);
  EXPECT_NE(with({{"settings", {"noise"}}, {"flicker", {0.5}}})
                .find("config.robustness.flicker: a grid for settings that are not in"),
            std::string::npos);
  EXPECT_NE(with({{"episodes", 21}}).find("config.robustness.episodes"), std::string::npos);
}

TEST(RobustnessStages, OnePerPolicyAndNoOtherHashMoves) {
  const auto plain = expand_stages(parse_config(base()));
  json j = base();
  j["robustness"] = {{"settings", {"switch", "fused", "noise"}},
                     {"switch_steps", {0, 30}},
                     {"noise", {0.2}},
                     {"episodes", 10}};
  const auto robust = expand_stages(parse_config(j));
  std::map<std::string, std::string> hashes;
  for (const auto& s : plain) hashes[s.key] = s.hash;
  int n = 0;
  for (const auto& s : robust) {
    if (s.kind == "robust") {
      ++n;
      EXPECT_EQ(s.config.at("episodes"), 10);
      EXPECT_EQ(s.deps.at("policy"), "policy" + s.key.substr(6));
      const bool uni = s.config.at("representation") == "attr";
      EXPECT_EQ(s.config.at("conditions").size(), uni ? 3u : 4u) << s.key;  // no fused for attr
      if (!uni) {
        EXPECT_EQ(s.config.at("conditions")[2], json({{"setting", "fused"}, {"level", 0.5}}));
      }
      continue;
    }
    if (s.kind == "report") {
      EXPECT_NE(hashes.at(s.key), s.hash);
      continue;
    }
    EXPECT_EQ(hashes.at(s.key), s.hash) << s.key;
  }
  EXPECT_EQ(n, 2 /* attr seeds */ + 2 * 2 /* gw: 2 modalities x 2 seeds */);
}

TEST(RobustnessResults, SettingColumnAggregatesCsvAndFigure) {
  std::vector<store::ResultRow> rows;
  for (int s = 0; s < 3; ++s) {
    store::ResultRow in = row("gw", "full", "attr", "", 0, s, 1800 + s);
    rows.push_back(in);
    in.test_modality = "v";
    in.normalised_return = 1500 + s;
    rows.push_back(in);
    for (double p : {0.25, 0.5}) rows.push_back(row("gw", "full", "attr", "flicker", p, s, 1700));
    rows.push_back(row("gw", "full", "attr", "noise", 0.1, s, 1600 + 10 * s));
    rows.push_back(row("attr", "all", "attr", "noise", 0.1, s, 1200));
  }
  const auto aggs = aggregate_results(rows, 1000, 0);
  ASSERT_EQ(aggs.size(), 6u);
  EXPECT_EQ(aggs[0].setting, "multimodal");  // the paper's bars first
  EXPECT_EQ(aggs[1].setting, "cross-modal");
  EXPECT_EQ(aggs[2].setting, "flicker");
  EXPECT_DOUBLE_EQ(aggs[2].level, 0.25);
  EXPECT_EQ(aggs[2].n, 3);
  EXPECT_EQ(aggs[4].setting, "noise");
  EXPECT_EQ(aggs[4].model, "attr");
  EXPECT_DOUBLE_EQ(aggs[5].mean, 1610);
  EXPECT_EQ(setting_label("flicker", 0.25), "flicker 0.25");
  EXPECT_EQ(setting_label("switch", 25), "switch@25");

  const std::string md = results_markdown(aggs);
  EXPECT_NE(md.find("| flicker 0.25 | gw | attr | attr | 3 | 1700.0 |"), std::string::npos) << md;
  const std::string csv = results_csv(rows);
  EXPECT_NE(csv.find(",normalised_return,level\n"), std::string::npos);
  EXPECT_NE(csv.find("simple-shapes,full,gw,ppo,0,attr,attr,multimodal,10,-200.000,-2000.000,"
                     "1800.000,\n"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find(",attr,attr,flicker,10,-300.000,-2000.000,1700.000,0.25\n"),
            std::string::npos);
  // Stage files round-trip the sensor columns; the paper's rows keep their format.
  const auto back = result_rows_from_json(result_rows_to_json(rows));
  EXPECT_EQ(back[2].sensor, "flicker");
  EXPECT_DOUBLE_EQ(back[2].level, 0.25);
  EXPECT_FALSE(result_rows_to_json(rows)[0].contains("sensor"));
  EXPECT_NE(paper_expectation(aggs[2]).find("holds"), std::string::npos);
  // Side by side: in-modality, cross-modal, then every condition in setting order.
  const std::string side = robustness_markdown(aggs);
  EXPECT_NE(side.find("| in-modality | cross-modal | flicker 0.25 | flicker 0.5 | noise 0.1 |"),
            std::string::npos)
      << side;
  EXPECT_NE(side.find("| simple-shapes | ppo | full | gw | attr | 1801.0 | 1501.0 | 1700.0 | "
                      "1700.0 | 1610.0 | holds"),
            std::string::npos)
      << side;
  EXPECT_NE(side.find("| simple-shapes | ppo | all | attr | attr | - | - | - | - | 1200.0 |"),
            std::string::npos)
      << side;
  EXPECT_EQ(robustness_markdown(aggregate_results({rows[0]})), "");

  // Figure 3 leaves the failing-sensor rows out; the robustness figure has them, with the
  // in-modality evaluation as flicker's p = 0 and the cross-modal one as p = 1.
  EXPECT_EQ(figure_svg(aggs, "simple-shapes", "ppo").find("flicker"), std::string::npos);
  const std::string svg = robustness_svg(aggs, "simple-shapes", "ppo");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("gw flicker 0.25: 1700.0"), std::string::npos);
  EXPECT_NE(svg.find("gw flicker 0: 1801.0"), std::string::npos);
  EXPECT_NE(svg.find("gw flicker 1: 1501.0"), std::string::npos);
  EXPECT_NE(svg.find("attr noise 0.1: 1200.0"), std::string::npos);
  EXPECT_EQ(robustness_svg(aggs, "factory", "ppo"), "");
}

TEST(RobustnessPresets, QuickAndStandardCarryASmallGrid) {
  for (const char* p : {"quick", "standard"}) {
    const ExperimentConfig c = parse_config(preset_config(p));
    EXPECT_TRUE(c.robustness.enabled()) << p;
    EXPECT_EQ(c.robustness.settings.size(), 6u);
  }
  EXPECT_FALSE(parse_config(preset_config("smoke")).robustness.enabled());
}
