// The API's tables as CSV: rows of flat JSON objects written under a fixed header, and the
// per-seed result rows and metric series in the API's vocabulary (docs/api.md, "Export").
// Numbers are written in full (shortest round-trip form), never rounded for display.
#pragma once

#include <string>
#include <vector>

#include "server/api_backend.h"
#include "store/records.h"

namespace gwrl::server {

// One line per row of `rows` (JSON objects), the cells in `columns` order; a missing key or
// null is an empty cell, strings are quoted when they hold a comma, quote or newline.
std::string json_rows_csv(const json& rows, const std::vector<std::string>& columns);

// A per-seed result row: environment, regime, representation, algorithm, train_modality,
// test_modality, setting, seed, episodes, normalised_return, mean_return, random_return,
// stage (the eval stage's id), and level (a failing-sensor row's k, p or s; setting is then
// the failing-sensor setting).
json seed_row_json(const store::ResultRow& r);
const std::vector<std::string>& seed_row_columns();

// Metric series {stage: {"key", "kind", "metrics": {name: [[step, value], ...]}}} as the
// long table stage, stage_key, metric, step, value.
std::string metrics_csv(const json& stages);

}  // namespace gwrl::server
