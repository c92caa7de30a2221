// Time-left estimates (see time_left.h).
#include "experiment/time_left.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <queue>
#include <set>

#include "experiment/stages.h"

namespace gwrl::experiment {
namespace {

using nlohmann::json;

json config_of(const store::StageRecord& s) {
  json c = json::parse(s.config, nullptr, false);
  return c.is_object() ? c : json::object();
}

// The stage's amount of work, for scaling a measurement of a differently sized stage.
double budget_of(const json& c) {
  for (const char* k : {"timesteps", "total_timesteps", "steps", "epochs", "size", "episodes"})
    if (c.contains(k) && c[k].is_number() && c[k].get<double>() > 0) return c[k].get<double>();
  return 0;
}

std::string text_of(const json& c, const char* key) {
  return c.contains(key) && c[key].is_string() ? c[key].get<std::string>() : "";
}

// Lookup keys, most specific first; the first one is matched without scaling.
std::vector<std::string> keys_of(const store::StageRecord& s, const json& c) {
  json without_seed = c;
  without_seed.erase("seed");
  const std::string env = text_of(c, "env");
  return {"config|" + s.kind + "|" + without_seed.dump(),
          "model|" + s.kind + "|" + env + "|" + text_of(c, "representation") + "|" +
              text_of(c, "train_modality"),
          "env|" + s.kind + "|" + env, "kind|" + s.kind};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool finished(const std::string& status) { return status == "done"; }
bool will_not_run(const std::string& status) {
  return status == "failed" || status == "cancelled" || status == "blocked";
}

}  // namespace

void StageCosts::add(const store::StageRecord& s) {
  if (s.status != "done") return;
  done_hashes_[s.hash] = true;
  if (s.cached || s.started_at <= 0 || s.finished_at < s.started_at) return;
  const json c = config_of(s);
  const Sample sample{s.finished_at - s.started_at, budget_of(c)};
  for (const auto& key : keys_of(s, c)) by_key_[key].push_back(sample);
  ++samples_;
}

std::optional<double> StageCosts::estimate(const store::StageRecord& s) const {
  if (done_hashes_.count(s.hash)) return 0.0;
  const json c = config_of(s);
  const double budget = budget_of(c);
  const auto keys = keys_of(s, c);
  for (size_t i = 0; i < keys.size(); ++i) {
    const auto it = by_key_.find(keys[i]);
    if (it == by_key_.end()) continue;
    std::vector<double> scaled;
    for (const auto& m : it->second)
      scaled.push_back(i > 0 && budget > 0 && m.budget > 0 ? m.seconds * budget / m.budget
                                                           : m.seconds);
    return median(scaled);
  }
  return std::nullopt;
}

StageTimeLeft stage_time_left(const store::StageRecord& s, const StageCosts& costs, double now) {
  if (finished(s.status) || will_not_run(s.status)) return {0.0};
  const std::optional<double> measured = costs.estimate(s);
  if (s.status != "running") return {measured};
  const double elapsed = std::max(0.0, now - s.started_at), p = std::clamp(s.progress, 0.0, 1.0);
  const std::optional<double> rest =
      measured ? std::optional<double>(std::max(0.0, *measured - elapsed)) : std::nullopt;
  // The rate says little in the first percent or seconds; trust it more as work is done.
  if (p < 0.01 || elapsed < 2) return {rest};
  const double by_rate = elapsed * (1 - p) / p;
  if (!rest) return {by_rate};
  return {p * by_rate + (1 - p) * *rest};
}

ExperimentTimeLeft experiment_time_left(const std::vector<store::StageRecord>& stages,
                                        const StageCosts& costs, int slots, double now) {
  ExperimentTimeLeft out;
  out.queue_bound = slots <= 0;
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < stages.size(); ++i) index[stages[i].key] = i;
  const size_t n = stages.size();
  std::vector<double> cost(n, 0), end_at(n, -1);
  std::vector<std::vector<size_t>> deps(n);
  std::vector<bool> pending(n, false);
  std::vector<bool> skipped(n, false);  // will never run: counts as ended at 0
  // Running stages hold slots from the start; pending ones wait for their inputs.
  using Event = std::pair<double, size_t>;  // (time it ends, stage)
  std::priority_queue<Event, std::vector<Event>, std::greater<>> ends;
  int busy = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto& s = stages[i];
    const json d = json::parse(s.deps, nullptr, false);
    if (d.is_object())
      for (const auto& [role, key] : d.items())
        if (key.is_string() && index.count(key.get<std::string>()))
          deps[i].push_back(index[key.get<std::string>()]);
    if (finished(s.status) || will_not_run(s.status)) {
      end_at[i] = 0;
      skipped[i] = will_not_run(s.status);
      continue;
    }
    const StageTimeLeft left = stage_time_left(s, costs, now);
    out.stages[s.id] = left;
    if (!left.seconds) ++out.unknown;
    cost[i] = left.seconds.value_or(0);
    if (s.status == "running") {
      ends.push({cost[i], i});
      ++busy;
    } else {
      pending[i] = true;
    }
  }
  // Each pending stage waits for its inputs to end (counted with repeats, as deps lists
  // them); one whose input will never run never starts. The ready ones are kept ordered as
  // the runner picks them: highest priority first, then the first listed. So the replay
  // costs O(n log n) plus the edges, not a scan of every stage per start.
  std::vector<std::vector<size_t>> dependents(n);
  std::vector<int> waiting(n, 0), priority(n, 0);
  std::vector<bool> never(n, false);
  std::set<std::pair<int, size_t>> ready;  // (-priority, stage)
  for (size_t i = 0; i < n; ++i) {
    if (!pending[i]) continue;
    priority[i] = stage_priority(stages[i].kind);
    for (size_t d : deps[i]) {
      dependents[d].push_back(i);
      if (skipped[d]) never[i] = true;
      if (end_at[d] < 0) ++waiting[i];
    }
    if (waiting[i] == 0 && !never[i]) ready.insert({-priority[i], i});
  }
  double t = 0;
  auto start_ready = [&] {
    while ((out.queue_bound || busy < slots) && !ready.empty()) {
      const size_t best = ready.begin()->second;
      ready.erase(ready.begin());
      pending[best] = false;
      ends.push({t + cost[best], best});
      ++busy;
    }
  };
  start_ready();
  while (!ends.empty()) {
    const auto [when, i] = ends.top();
    ends.pop();
    t = when;
    end_at[i] = when;
    --busy;
    out.seconds = std::max(out.seconds, when);
    for (size_t k : dependents[i])
      if (pending[k] && --waiting[k] == 0 && !never[k]) ready.insert({-priority[k], k});
    start_ready();
  }
  return out;
}

}  // namespace gwrl::experiment
