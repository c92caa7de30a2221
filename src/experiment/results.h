// Result rows of an experiment (one per policy seed and test modality), their aggregation
// over seeds with 95% bootstrap confidence intervals (the paper's Figure 3 convention),
// and export as CSV, JSON or a Markdown table.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "store/records.h"

namespace gwrl::experiment {

// One bar of Figure 3: a model, trained on one modality, tested on one, over seeds.
struct Aggregate {
  std::string env, regime, model, algorithm, train_modality, test_modality;
  // unimodal | multimodal | cross-modal, or a failing-sensor setting (switch, flicker, ...)
  std::string setting;
  std::string sensor;  // the failing-sensor setting, "" for the paper's
  double level = 0;    // its k, p or s
  bool robustness() const { return !sensor.empty(); }
  int n = 0;                                  // seeds
  double mean = 0;                            // of the normalised return
  double ci_low = 0, ci_high = 0;             // 95% bootstrap interval of the mean
  double mean_return = 0, random_return = 0;  // raw means, for reference
};

std::string setting_of(const std::string& model, const std::string& train, const std::string& test);
// The row's setting: its failing-sensor setting, or setting_of its modalities.
std::string setting_of(const store::ResultRow& r);
// "flicker 0.25", "switch@25", "fused"; the setting itself for the paper's rows.
std::string setting_label(const std::string& setting, double level);

// Percentile bootstrap of the mean over `values` (resampled `samples` times, seeded).
void bootstrap_ci(const std::vector<double>& values, int samples, uint64_t seed, double& low,
                  double& high);

// Groups rows by (env, regime, model, algorithm, train, test, sensor setting, level), in a
// stable order: the paper's bars first, then the failing-sensor ones.
std::vector<Aggregate> aggregate_results(const std::vector<store::ResultRow>& rows,
                                         int samples = 10000, uint64_t seed = 0);

std::string results_csv(const std::vector<store::ResultRow>& rows);
nlohmann::json results_json(const std::vector<store::ResultRow>& rows,
                            const std::vector<Aggregate>& aggs);
// A Markdown table of the aggregates, one line per bar.
std::string results_markdown(const std::vector<Aggregate>& aggs);

nlohmann::json result_row_json(const store::ResultRow& r);
// One aggregate as JSON: env, regime, model, algorithm, train_modality, test_modality,
// setting, level (null for the paper's bars), seeds, mean, ci_low, ci_high, mean_return,
// random_return. `env_key` and `model_key` rename the first and third (the HTTP API says
// "environment" and "representation").
nlohmann::json aggregate_json(const Aggregate& a, const std::string& env_key = "env",
                              const std::string& model_key = "model");

// The row of an eval stage for one test modality: who was evaluated comes from the stage's
// config (env, regime, representation, algorithm, seed, train_modality, episodes); the
// normalised return is mean_return - random_return.
store::ResultRow eval_result_row(const nlohmann::json& eval_config,
                                 const std::string& test_modality, double mean_return,
                                 double random_return);
// The row of a robustness stage for one failing-sensor condition (test_modality: the
// training modality the condition starts from).
store::ResultRow robust_result_row(const nlohmann::json& robust_config, const std::string& sensor,
                                   double level, int64_t episodes, double mean_return,
                                   double random_return);

// A stage's results.json: the rows as stored, without the derived "setting", so the
// runner's writer and every reader (runner recovery, the report stage) agree on one format.
nlohmann::json result_rows_to_json(const std::vector<store::ResultRow>& rows);
// Throws nlohmann::json::exception naming the missing or mistyped field.
std::vector<store::ResultRow> result_rows_from_json(const nlohmann::json& rows);

// What the paper reports for a bar. The paper gives Figure 3 (PPO) and Figure 5 (A2C,
// Simple Shapes) but no table, so this is the text's qualitative statement for that bar,
// e.g. "near the unimodal baseline" or "poor transfer" (section "Results").
std::string paper_expectation(const Aggregate& a);
// The Markdown table with a column of paper_expectation.
std::string results_markdown_with_paper(const std::vector<Aggregate>& aggs);
// The failing-sensor results side by side: a line per (env, algorithm, regime, model, training
// modality), columns in-modality, cross-modal and every failing-sensor condition (mean over
// seeds of the normalised return), then what the theory predicts. "" without such rows.
std::string robustness_markdown(const std::vector<Aggregate>& aggs);

}  // namespace gwrl::experiment
