// A result row as an eval or robust stage writes it, for the tests of aggregation, tables
// and figures: the normalised return given, the mean return derived from it.
#pragma once

#include <string>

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

}  // namespace gwrl::test
