// A result row as an eval or robust stage writes it, for the tests of aggregation, tables
// and figures: the normalised return given, the mean return derived from it; and rows by
// their key, to compare two runs' results.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "store/records.h"

namespace gwrl::test {

inline store::ResultRow result_row(const std::string& model, const std::string& regime,
                                   const std::string& train, const std::string& test, int seed,
                                   double norm, double random_return) {
  store::ResultRow r;
  r.env = "simple-shapes";
  r.regime = regime;
  r.model = model;
  r.algorithm = "ppo";
  r.seed = seed;
  r.train_modality = train;
  r.test_modality = test;
  r.episodes = 10;
  r.random_return = random_return;
  r.mean_return = norm + random_return;
  r.normalised_return = norm;
  return r;
}

// Each row's `field` (the mean return, or the normalised one) by
// "model/regime/train/test/seed".
inline std::map<std::string, double> returns_by_row(
    const std::vector<store::ResultRow>& rows,
    double store::ResultRow::*field = &store::ResultRow::mean_return) {
  std::map<std::string, double> m;
  for (const auto& r : rows)
    m[r.model + "/" + r.regime + "/" + r.train_modality + "/" + r.test_modality + "/" +
      std::to_string(r.seed)] = r.*field;
  return m;
}

}  // namespace gwrl::test
