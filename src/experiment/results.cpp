// Aggregation and export of result rows (see results.h).
#include "experiment/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>

#include "rl/bootstrap.h"
#include "rl/evaluation.h"
#include "util/rng.h"

namespace gwrl::experiment {
namespace {

int model_rank(const std::string& m) {
  static const std::vector<std::string> order = {"attr", "v", "gw", "gw_nocycle", "clip", "avae"};
  auto it = std::find(order.begin(), order.end(), m);
  return int(it - order.begin());
}

int setting_rank(const std::string& s) { return s == "unimodal" ? 0 : s == "multimodal" ? 1 : 2; }

std::string fmt(double v, int decimals = 1) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::string setting_of(const std::string& model, const std::string& train,
                       const std::string& test) {
  if (model == "attr" || model == "v") return "unimodal";
  return train == test ? "multimodal" : "cross-modal";
}

void bootstrap_ci(const std::vector<double>& values, int samples, uint64_t seed, double& low,
                  double& high) {
  if (values.empty()) {
    low = high = 0;
    return;
  }
  Rng rng(seed);
  const rl::ConfidenceInterval ci = rl::bootstrap_ci(values, samples, 0.95, rng);
  low = ci.low;
  high = ci.high;
}

std::vector<Aggregate> aggregate_results(const std::vector<store::ResultRow>& rows, int samples,
                                         uint64_t seed) {
  using Key =
      std::tuple<std::string, std::string, std::string, std::string, std::string, std::string>;
  std::map<Key, std::vector<const store::ResultRow*>> groups;
  for (const auto& r : rows)
    groups[{r.env, r.regime, r.model, r.algorithm, r.train_modality, r.test_modality}].push_back(
        &r);
  std::vector<Aggregate> out;
  for (const auto& [k, g] : groups) {
    Aggregate a;
    std::tie(a.env, a.regime, a.model, a.algorithm, a.train_modality, a.test_modality) = k;
    a.setting = setting_of(a.model, a.train_modality, a.test_modality);
    a.n = int(g.size());
    std::vector<double> v;
    for (const auto* r : g) {
      v.push_back(r->normalised_return);
      a.mean_return += r->mean_return / double(g.size());
      a.random_return += r->random_return / double(g.size());
    }
    for (double x : v) a.mean += x / double(v.size());
    bootstrap_ci(v, samples, mix_seed(seed, out.size()), a.ci_low, a.ci_high);
    out.push_back(a);
  }
  std::stable_sort(out.begin(), out.end(), [](const Aggregate& x, const Aggregate& y) {
    return std::make_tuple(x.env, x.algorithm, x.regime, setting_rank(x.setting),
                           model_rank(x.model), x.train_modality, x.test_modality) <
           std::make_tuple(y.env, y.algorithm, y.regime, setting_rank(y.setting),
                           model_rank(y.model), y.train_modality, y.test_modality);
  });
  return out;
}

nlohmann::json result_row_json(const store::ResultRow& r) {
  return {{"env", r.env},
          {"regime", r.regime},
          {"model", r.model},
          {"algorithm", r.algorithm},
          {"seed", r.seed},
          {"train_modality", r.train_modality},
          {"test_modality", r.test_modality},
          {"setting", setting_of(r.model, r.train_modality, r.test_modality)},
          {"episodes", r.episodes},
          {"mean_return", r.mean_return},
          {"random_return", r.random_return},
          {"normalised_return", r.normalised_return}};
}

store::ResultRow eval_result_row(const nlohmann::json& c, const std::string& test_modality,
                                 double mean_return, double random_return) {
  store::ResultRow r;
  r.env = c.at("env");
  r.regime = c.at("regime");
  r.model = c.at("representation");
  r.algorithm = c.at("algorithm");
  r.seed = c.at("seed");
  r.train_modality = c.at("train_modality");
  r.test_modality = test_modality;
  r.episodes = c.at("episodes");
  r.mean_return = mean_return;
  r.random_return = random_return;
  r.normalised_return = rl::normalised_return(mean_return, random_return);
  return r;
}

nlohmann::json result_rows_to_json(const std::vector<store::ResultRow>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rows)
    a.push_back({{"env", r.env},
                 {"regime", r.regime},
                 {"model", r.model},
                 {"algorithm", r.algorithm},
                 {"seed", r.seed},
                 {"train_modality", r.train_modality},
                 {"test_modality", r.test_modality},
                 {"episodes", r.episodes},
                 {"mean_return", r.mean_return},
                 {"random_return", r.random_return},
                 {"normalised_return", r.normalised_return}});
  return a;
}

std::vector<store::ResultRow> result_rows_from_json(const nlohmann::json& rows) {
  std::vector<store::ResultRow> out;
  for (const auto& j : rows) {
    store::ResultRow r;
    r.env = j.at("env");
    r.regime = j.at("regime");
    r.model = j.at("model");
    r.algorithm = j.at("algorithm");
    r.seed = j.at("seed");
    r.train_modality = j.at("train_modality");
    r.test_modality = j.at("test_modality");
    r.episodes = j.at("episodes");
    r.mean_return = j.at("mean_return");
    r.random_return = j.at("random_return");
    r.normalised_return = j.at("normalised_return");
    out.push_back(r);
  }
  return out;
}

std::string results_csv(const std::vector<store::ResultRow>& rows) {
  std::ostringstream os;
  os << "env,regime,model,algorithm,seed,train_modality,test_modality,setting,episodes,mean_return,"
        "random_return,normalised_return\n";
  for (const auto& r : rows) {
    os << csv_field(r.env) << ',' << csv_field(r.regime) << ',' << csv_field(r.model) << ','
       << csv_field(r.algorithm) << ',' << r.seed << ',' << r.train_modality << ','
       << r.test_modality << ',' << setting_of(r.model, r.train_modality, r.test_modality) << ','
       << r.episodes << ',' << fmt(r.mean_return, 3) << ',' << fmt(r.random_return, 3) << ','
       << fmt(r.normalised_return, 3) << '\n';
  }
  return os.str();
}

nlohmann::json results_json(const std::vector<store::ResultRow>& rows,
                            const std::vector<Aggregate>& aggs) {
  nlohmann::json j;
  j["rows"] = nlohmann::json::array();
  for (const auto& r : rows) j["rows"].push_back(result_row_json(r));
  j["aggregates"] = nlohmann::json::array();
  for (const auto& a : aggs)
    j["aggregates"].push_back({{"env", a.env},
                               {"regime", a.regime},
                               {"model", a.model},
                               {"algorithm", a.algorithm},
                               {"train_modality", a.train_modality},
                               {"test_modality", a.test_modality},
                               {"setting", a.setting},
                               {"seeds", a.n},
                               {"mean", a.mean},
                               {"ci_low", a.ci_low},
                               {"ci_high", a.ci_high},
                               {"mean_return", a.mean_return},
                               {"random_return", a.random_return}});
  return j;
}

namespace {

// The columns both markdown tables share, up to and including the interval: "| env | ... | [lo, hi]
// | ".
void write_markdown_row_start(std::ostream& os, const Aggregate& a) {
  os << "| " << a.env << " | " << a.algorithm << " | " << a.regime << " | " << a.setting << " | "
     << a.model << " | " << a.train_modality << " | " << a.test_modality << " | " << a.n << " | "
     << fmt(a.mean) << " | [" << fmt(a.ci_low) << ", " << fmt(a.ci_high) << "] | ";
}

}  // namespace

std::string results_markdown(const std::vector<Aggregate>& aggs) {
  std::ostringstream os;
  os << "| env | algo | regime | setting | model | train | test | seeds | normalised return | 95% "
        "CI | "
        "raw return | random |\n";
  os << "|---|---|---|---|---|---|---|---|---:|---|---:|---:|\n";
  for (const auto& a : aggs) {
    write_markdown_row_start(os, a);
    os << fmt(a.mean_return) << " | " << fmt(a.random_return) << " |\n";
  }
  return os.str();
}

std::string paper_expectation(const Aggregate& a) {
  const bool shapes = a.env == "simple-shapes", full = a.regime == "full";
  if (a.setting == "unimodal") {
    if (shapes) return "upper baseline (attr and v alike: fully observable)";
    return a.model == "attr" ? "upper baseline" : "below attr (partial observability)";
  }
  if (a.setting == "multimodal") {
    if (a.model == "gw")
      return full ? "similar to the attr baseline"
                  : "near the baseline in both modalities (only model without a drop)";
    if (a.model == "gw_nocycle")
      return full ? "similar to the attr baseline" : "drops in at least one modality";
    if (a.model == "avae")
      return full ? (shapes ? "similar to the baseline" : "degraded")
                  : "drops in at least one modality";
    if (a.model == "clip") return full ? "poor" : "poor / drops in at least one modality";
  }
  if (a.model == "gw") return "nearly optimal zero-shot transfer (close to in-modality)";
  if (a.model == "avae")
    return full && shapes ? "transfers (the only other model that does)" : "does not transfer well";
  return "does not transfer well";
}

std::string results_markdown_with_paper(const std::vector<Aggregate>& aggs) {
  std::ostringstream os;
  os << "| env | algo | regime | setting | model | train | test | seeds | normalised return | 95% "
        "CI | "
        "paper (qualitative, Fig. 3/5 and text) |\n";
  os << "|---|---|---|---|---|---|---|---|---:|---|---|\n";
  for (const auto& a : aggs) {
    write_markdown_row_start(os, a);
    os << paper_expectation(a) << " |\n";
  }
  return os.str();
}

}  // namespace gwrl::experiment
