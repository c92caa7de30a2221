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

int setting_rank(const std::string& s) {
  if (s == "unimodal") return 0;
  if (s == "multimodal") return 1;
  if (s == "cross-modal") return 2;
  static const std::vector<std::string> sensors = {"switch", "switch_back", "flicker",
                                                   "noise",  "fused",       "fused_cut"};
  return 3 + int(std::find(sensors.begin(), sensors.end(), s) - sensors.begin());
}

std::string level_text(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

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

// Beyond the paper: what the theory predicts under a failing sensor (docs/results.md,
// "Robustness"). The GW maps both modalities to one code, so its policies should hold
// through a switch; the others' two codes differ, so theirs should drop.
std::string robustness_prediction(const Aggregate& a) {
  if (a.model == "attr" || a.model == "v")
    return a.setting == "noise" ? "degrades with s" : "drops (the other sensor is dead)";
  if (a.setting == "noise") return "degrades with s";
  if (a.model == "gw") return "holds (both modalities map to one code)";
  if (a.model == "avae") return "between: transfers where its cross-modal does";
  return "drops (two different codes)";
}

}  // namespace

std::string setting_of(const std::string& model, const std::string& train,
                       const std::string& test) {
  if (model == "attr" || model == "v") return "unimodal";
  return train == test ? "multimodal" : "cross-modal";
}

std::string setting_of(const store::ResultRow& r) {
  return r.sensor.empty() ? setting_of(r.model, r.train_modality, r.test_modality) : r.sensor;
}

std::string setting_label(const std::string& setting, double level) {
  if (setting == "switch" || setting == "switch_back" || setting == "fused_cut")
    return setting + "@" + level_text(level);
  if (setting == "flicker" || setting == "noise") return setting + " " + level_text(level);
  return setting;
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
  using Key = std::tuple<std::string, double, std::string, std::string, std::string, std::string,
                         std::string, std::string>;
  std::map<Key, std::vector<const store::ResultRow*>> groups;
  for (const auto& r : rows)
    groups[{r.sensor, r.level, r.env, r.regime, r.model, r.algorithm, r.train_modality,
            r.test_modality}]
        .push_back(&r);
  std::vector<Aggregate> out;
  for (const auto& [k, g] : groups) {
    Aggregate a;
    std::tie(a.sensor, a.level, a.env, a.regime, a.model, a.algorithm, a.train_modality,
             a.test_modality) = k;
    a.setting = setting_of(*g.front());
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
    if (x.robustness() != y.robustness()) return y.robustness();
    if (x.robustness())  // by setting and level, then the lines of one figure point
      return std::make_tuple(x.env, x.algorithm, setting_rank(x.setting), x.level, x.regime,
                             model_rank(x.model), x.train_modality) <
             std::make_tuple(y.env, y.algorithm, setting_rank(y.setting), y.level, y.regime,
                             model_rank(y.model), y.train_modality);
    return std::make_tuple(x.env, x.algorithm, x.regime, setting_rank(x.setting),
                           model_rank(x.model), x.train_modality, x.test_modality) <
           std::make_tuple(y.env, y.algorithm, y.regime, setting_rank(y.setting),
                           model_rank(y.model), y.train_modality, y.test_modality);
  });
  return out;
}

namespace {
// The fields every result row has, in a stage's results.json and in the API alike.
nlohmann::json common_row_fields(const store::ResultRow& r) {
  return {{"env", r.env},
          {"regime", r.regime},
          {"model", r.model},
          {"algorithm", r.algorithm},
          {"seed", r.seed},
          {"train_modality", r.train_modality},
          {"test_modality", r.test_modality},
          {"episodes", r.episodes},
          {"mean_return", r.mean_return},
          {"random_return", r.random_return},
          {"normalised_return", r.normalised_return}};
}
}  // namespace

nlohmann::json result_row_json(const store::ResultRow& r) {
  nlohmann::json j = common_row_fields(r);
  j["setting"] = setting_of(r);
  j["level"] = r.sensor.empty() ? nlohmann::json(nullptr) : nlohmann::json(r.level);
  return j;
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

store::ResultRow robust_result_row(const nlohmann::json& c, const std::string& sensor, double level,
                                   int64_t episodes, double mean_return, double random_return) {
  store::ResultRow r = eval_result_row(c, c.at("train_modality"), mean_return, random_return);
  r.episodes = episodes;
  r.sensor = sensor;
  r.level = level;
  return r;
}

nlohmann::json result_rows_to_json(const std::vector<store::ResultRow>& rows) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : rows) {
    nlohmann::json j = common_row_fields(r);
    if (!r.sensor.empty()) {  // the paper's rows keep their format (and stages their hashes)
      j["sensor"] = r.sensor;
      j["level"] = r.level;
    }
    a.push_back(j);
  }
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
    r.sensor = j.value("sensor", "");
    r.level = j.value("level", 0.0);
    out.push_back(r);
  }
  return out;
}

std::string results_csv(const std::vector<store::ResultRow>& rows) {
  std::ostringstream os;
  os << "env,regime,model,algorithm,seed,train_modality,test_modality,setting,episodes,mean_return,"
        "random_return,normalised_return,level\n";
  for (const auto& r : rows) {
    os << csv_field(r.env) << ',' << csv_field(r.regime) << ',' << csv_field(r.model) << ','
       << csv_field(r.algorithm) << ',' << r.seed << ',' << r.train_modality << ','
       << r.test_modality << ',' << setting_of(r) << ',' << r.episodes << ','
       << fmt(r.mean_return, 3) << ',' << fmt(r.random_return, 3) << ','
       << fmt(r.normalised_return, 3) << ',' << (r.sensor.empty() ? "" : level_text(r.level))
       << '\n';
  }
  return os.str();
}

nlohmann::json results_json(const std::vector<store::ResultRow>& rows,
                            const std::vector<Aggregate>& aggs) {
  nlohmann::json j;
  j["rows"] = nlohmann::json::array();
  for (const auto& r : rows) j["rows"].push_back(result_row_json(r));
  j["aggregates"] = nlohmann::json::array();
  for (const auto& a : aggs) j["aggregates"].push_back(aggregate_json(a));
  return j;
}

nlohmann::json aggregate_json(const Aggregate& a, const std::string& env_key,
                              const std::string& model_key) {
  return {{env_key, a.env},
          {"regime", a.regime},
          {model_key, a.model},
          {"algorithm", a.algorithm},
          {"train_modality", a.train_modality},
          {"test_modality", a.test_modality},
          {"setting", a.setting},
          {"level", a.robustness() ? nlohmann::json(a.level) : nlohmann::json(nullptr)},
          {"seeds", a.n},
          {"mean", a.mean},
          {"ci_low", a.ci_low},
          {"ci_high", a.ci_high},
          {"mean_return", a.mean_return},
          {"random_return", a.random_return}};
}

namespace {

// The columns both markdown tables share, up to and including the interval: "| env | ... | [lo, hi]
// | ".
void write_markdown_row_start(std::ostream& os, const Aggregate& a) {
  os << "| " << a.env << " | " << a.algorithm << " | " << a.regime << " | "
     << setting_label(a.setting, a.level) << " | " << a.model << " | " << a.train_modality << " | "
     << a.test_modality << " | " << a.n << " | " << fmt(a.mean) << " | [" << fmt(a.ci_low) << ", "
     << fmt(a.ci_high) << "] | ";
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
  if (a.robustness()) return robustness_prediction(a);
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

std::string robustness_markdown(const std::vector<Aggregate>& aggs) {
  using Line = std::tuple<std::string, std::string, std::string, int, std::string>;
  std::vector<std::pair<int, double>> conditions;  // (setting rank, level), sorted
  std::map<std::pair<int, double>, std::string> labels;
  std::map<Line, std::map<std::pair<int, double>, const Aggregate*>> cells;
  std::map<Line, const Aggregate*> in, cross;
  for (const auto& a : aggs) {
    const Line line{a.env, a.algorithm, a.regime, model_rank(a.model), a.train_modality};
    if (!a.robustness()) {
      (a.train_modality == a.test_modality ? in : cross)[line] = &a;
      continue;
    }
    const std::pair<int, double> c{setting_rank(a.setting), a.level};
    if (!labels.count(c)) conditions.push_back(c);
    labels[c] = setting_label(a.setting, a.level);
    cells[line][c] = &a;
  }
  if (cells.empty()) return "";
  std::sort(conditions.begin(), conditions.end());
  std::ostringstream os;
  os << "| env | algo | regime | model | train | in-modality | cross-modal |";
  for (const auto& c : conditions) os << ' ' << labels[c] << " |";
  os << " theory (switch) |\n|---|---|---|---|---|---:|---:|";
  for (size_t i = 0; i < conditions.size(); ++i) os << "---:|";
  os << "---|\n";
  auto cell = [](const Aggregate* a) { return a ? fmt(a->mean) : std::string("-"); };
  for (const auto& [line, row] : cells) {
    const Aggregate& any = *row.begin()->second;
    os << "| " << any.env << " | " << any.algorithm << " | " << any.regime << " | " << any.model
       << " | " << any.train_modality << " | " << cell(in.count(line) ? in[line] : nullptr) << " | "
       << cell(cross.count(line) ? cross[line] : nullptr) << " |";
    for (const auto& c : conditions) {
      const auto it = row.find(c);
      os << ' ' << cell(it == row.end() ? nullptr : it->second) << " |";
    }
    Aggregate sw = any;
    sw.setting = "switch";
    os << ' ' << robustness_prediction(sw) << " |\n";
  }
  return os.str();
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
