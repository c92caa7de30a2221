// Result aggregation (bootstrap intervals over seeds) and the CSV, JSON, Markdown and
// SVG outputs.
#include "experiment/results.h"

#include <gtest/gtest.h>

#include <sstream>

#include "common/result_row.h"
#include "experiment/figures.h"

using namespace gwrl;
using namespace gwrl::experiment;

namespace {

store::ResultRow row(const std::string& model, const std::string& regime, const std::string& train,
                     const std::string& test, int seed, double norm) {
  return test::result_row(model, regime, train, test, seed, norm, -2244);
}

std::vector<store::ResultRow> sample_rows() {
  std::vector<store::ResultRow> rows;
  for (int s = 0; s < 5; ++s) {
    rows.push_back(row("attr", "all", "attr", "attr", s, 1900 + 10 * s));
    rows.push_back(row("gw", "low", "attr", "attr", s, 1800 + 5 * s));
    rows.push_back(row("gw", "low", "attr", "v", s, 1700 + 5 * s));
    rows.push_back(row("clip", "low", "v", "attr", s, -100.0 * s));
  }
  return rows;
}

}  // namespace

TEST(Results, BootstrapIntervalBracketsTheMean) {
  double lo, hi;
  bootstrap_ci({1, 2, 3, 4, 5}, 5000, 1, lo, hi);
  EXPECT_LT(lo, 3.0);
  EXPECT_GT(hi, 3.0);
  EXPECT_GE(lo, 1.0);
  EXPECT_LE(hi, 5.0);
  bootstrap_ci({7, 7, 7}, 1000, 1, lo, hi);
  EXPECT_DOUBLE_EQ(lo, 7);
  EXPECT_DOUBLE_EQ(hi, 7);
  double lo2, hi2;
  bootstrap_ci({1, 2, 3, 4, 5}, 5000, 1, lo2, hi2);  // seeded: reproducible
  bootstrap_ci({1, 2, 3, 4, 5}, 5000, 1, lo, hi);
  EXPECT_DOUBLE_EQ(lo, lo2);
  EXPECT_DOUBLE_EQ(hi, hi2);
}

TEST(Results, AggregatesPerBarInFigureOrder) {
  const auto aggs = aggregate_results(sample_rows(), 2000);
  ASSERT_EQ(aggs.size(), 4u);
  EXPECT_EQ(aggs[0].model, "attr");  // regime "all" sorts first, unimodal first
  EXPECT_EQ(aggs[0].setting, "unimodal");
  EXPECT_EQ(aggs[1].setting, "multimodal");
  EXPECT_EQ(aggs[2].setting, "cross-modal");
  EXPECT_EQ(aggs[0].n, 5);
  EXPECT_DOUBLE_EQ(aggs[0].mean, 1920);
  EXPECT_NEAR(aggs[0].mean_return, 1920 - 2244, 1e-9);
  EXPECT_LE(aggs[0].ci_low, aggs[0].mean);
  EXPECT_GE(aggs[0].ci_high, aggs[0].mean);
}

TEST(Results, CsvHasOneLinePerRow) {
  const auto rows = sample_rows();
  const std::string csv = results_csv(rows);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(
      line,
      "env,regime,model,algorithm,seed,train_modality,test_modality,setting,episodes,mean_return,"
      "random_return,normalised_return,level");  // level: failing-sensor rows only
  int n = 0;
  while (std::getline(in, line)) ++n;
  EXPECT_EQ(n, int(rows.size()));
  EXPECT_NE(
      csv.find("simple-shapes,low,gw,ppo,0,attr,v,cross-modal,10,-544.000,-2244.000,1700.000,\n"),
      std::string::npos);
}

TEST(Results, JsonCarriesRowsAndAggregates) {
  const auto rows = sample_rows();
  const auto j = results_json(rows, aggregate_results(rows, 1000));
  ASSERT_EQ(j.at("rows").size(), rows.size());
  ASSERT_EQ(j.at("aggregates").size(), 4u);
  EXPECT_EQ(j["rows"][0]["model"], "attr");
  EXPECT_EQ(j["aggregates"][2]["setting"], "cross-modal");
  EXPECT_EQ(j["aggregates"][2]["seeds"], 5);
  EXPECT_TRUE(j["aggregates"][2].contains("ci_low"));
  EXPECT_EQ(nlohmann::json::parse(j.dump()), j);
}

TEST(Results, MarkdownTableHasHeaderAndOneLinePerBar) {
  const std::string md = results_markdown(aggregate_results(sample_rows(), 1000));
  std::istringstream in(md);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    EXPECT_EQ(line.front(), '|');
    EXPECT_EQ(line.back(), '|');
    ++n;
  }
  EXPECT_EQ(n, 2 + 4);
  EXPECT_NE(md.find("| simple-shapes | ppo | low | cross-modal | gw | attr | v | 5 | 1710.0 |"),
            std::string::npos)
      << md;
}

TEST(Figures, SvgHasABarPerAggregateInEachRegimePanel) {
  const auto aggs = aggregate_results(sample_rows(), 1000);
  const std::string svg = figure_svg(aggs, "simple-shapes", "ppo");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  size_t bars = 0;
  for (size_t p = svg.find("<rect x="); p != std::string::npos; p = svg.find("<rect x=", p + 1))
    ++bars;
  EXPECT_EQ(bars, 4u);  // one regime panel: attr (unimodal, shown in every panel), 3 GW/CLIP bars
  EXPECT_NE(svg.find("unimodal"), std::string::npos);
  EXPECT_NE(svg.find("cross-modal"), std::string::npos);
  EXPECT_NE(svg.find("low data regime"), std::string::npos);
  EXPECT_NE(svg.find("gw attr\u2192v: 1710.0"), std::string::npos);
}

// The stage results.json format is written by the runner and read back by recovery and
// the report stage; a field lost on either side would silently zero it.
TEST(Results, StageRowsJsonRoundTrip) {
  const auto rows = sample_rows();
  const auto back = result_rows_from_json(result_rows_to_json(rows));
  ASSERT_EQ(back.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(back[i].env, rows[i].env);
    EXPECT_EQ(back[i].regime, rows[i].regime);
    EXPECT_EQ(back[i].model, rows[i].model);
    EXPECT_EQ(back[i].algorithm, rows[i].algorithm);
    EXPECT_EQ(back[i].seed, rows[i].seed);
    EXPECT_EQ(back[i].train_modality, rows[i].train_modality);
    EXPECT_EQ(back[i].test_modality, rows[i].test_modality);
    EXPECT_EQ(back[i].episodes, rows[i].episodes);
    EXPECT_EQ(back[i].mean_return, rows[i].mean_return);
    EXPECT_EQ(back[i].random_return, rows[i].random_return);
    EXPECT_EQ(back[i].normalised_return, rows[i].normalised_return);
  }
  EXPECT_FALSE(result_rows_to_json(rows)[0].contains("setting"));
}

TEST(Results, StageRowsJsonMissingFieldThrows) {
  auto j = result_rows_to_json(sample_rows());
  j[1].erase("mean_return");
  EXPECT_THROW(result_rows_from_json(j), nlohmann::json::exception);
}

TEST(Results, EvalResultRowFromStageConfig) {
  const nlohmann::json c = {{"env", "factory"},
                            {"regime", "low"},
                            {"representation", "gw"},
                            {"algorithm", "a2c"},
                            {"seed", 3},
                            {"train_modality", "attr"},
                            {"episodes", 20},
                            {"test_modalities", {"v"}}};
  const store::ResultRow r = eval_result_row(c, "v", -150.5, -2000);
  EXPECT_EQ(r.env, "factory");
  EXPECT_EQ(r.regime, "low");
  EXPECT_EQ(r.model, "gw");
  EXPECT_EQ(r.algorithm, "a2c");
  EXPECT_EQ(r.seed, 3);
  EXPECT_EQ(r.train_modality, "attr");
  EXPECT_EQ(r.test_modality, "v");
  EXPECT_EQ(r.episodes, 20);
  EXPECT_EQ(r.mean_return, -150.5);
  EXPECT_EQ(r.random_return, -2000);
  EXPECT_EQ(r.normalised_return, 1849.5);
  EXPECT_THROW(eval_result_row(nlohmann::json::object(), "v", 0, 0), nlohmann::json::exception);
}
