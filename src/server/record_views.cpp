// Record views (see record_views.h).
#include "server/record_views.h"

#include <filesystem>

#include "server/launch_form.h"

namespace gwrl::server {

std::optional<int64_t> row_id(const std::string& text) {
  bool ok = !text.empty() && text.size() <= 18;
  for (char c : text) ok = ok && c >= '0' && c <= '9';
  if (!ok || std::stoll(text) <= 0) return std::nullopt;
  return std::stoll(text);
}

json time_or_null(double t) { return t > 0 ? json(t) : json(nullptr); }

namespace {

json seconds_or_null(const std::optional<double>& s) { return s ? json(*s) : json(nullptr); }

std::string artifact_kind(const std::string& name) {
  if (name.find("travers") != std::string::npos) return "traversal";
  if (name.find("reconstruct") != std::string::npos) return "reconstruction";
  if (name.find("translat") != std::string::npos) return "translation";
  if (name.find("fig") != std::string::npos) return "figure";
  if (name.find("contact") != std::string::npos || name.find("sample") != std::string::npos)
    return "dataset";
  return "other";
}

}  // namespace

json stage_json(const store::StageRecord& s, const std::map<std::string, int64_t>& id_of_key,
                const experiment::ExperimentTimeLeft& left) {
  json deps = json::array();
  const json roles = json::parse(s.deps);  // a named object: items() of a temporary would dangle
  for (const auto& [role, key] : roles.items()) {
    const auto it = id_of_key.find(key.get<std::string>());
    if (it != id_of_key.end()) deps.push_back(std::to_string(it->second));
  }
  return {{"id", std::to_string(s.id)},
          {"key", s.key},
          {"kind", s.kind},
          {"label", s.key},
          {"status", s.status},
          {"progress", s.status == "done" ? 1.0 : s.progress},
          {"deps", deps},
          {"started_at", time_or_null(s.started_at)},
          {"finished_at", time_or_null(s.finished_at)},
          {"error", s.error.empty() ? json(nullptr) : json(s.error)},
          {"cached", s.cached},
          {"job", s.job.empty() ? json(nullptr) : json(s.job)},
          {"time_left",
           left.stages.count(s.id) ? seconds_or_null(left.stages.at(s.id).seconds) : json(0.0)}};
}

json time_left_json(const experiment::ExperimentTimeLeft& t) {
  return {{"seconds", t.seconds}, {"unknown_stages", t.unknown}, {"queue_bound", t.queue_bound}};
}

json experiment_json(const experiment::ExperimentSummary& s, const json& time_left) {
  const auto& e = s.experiment;
  const json config = json::parse(e.config);
  const json executor = e.executor.empty() ? json() : json::parse(e.executor, nullptr, false);
  return {{"id", std::to_string(e.id)},
          {"name", e.name},
          {"preset", matching_preset(config)},
          {"status", e.status},
          {"progress", e.status == "done" ? 1.0 : s.progress},
          {"created_at", time_or_null(e.created_at)},
          {"started_at", time_or_null(e.started_at)},
          {"finished_at", time_or_null(e.finished_at)},
          {"error", e.error.empty() ? json(nullptr) : json(e.error)},
          {"stages",
           {{"total", s.total},
            {"done", s.done},
            {"running", s.running},
            {"failed", s.failed},
            {"cached", s.cached}}},
          {"time_left", time_left},
          // Where its stages run (experiment/executor_options.h); null: never chosen.
          {"executor", executor.is_discarded() ? json(nullptr) : executor},
          {"config", config}};
}

bool is_picture(const std::string& name) {
  const auto ext = std::filesystem::path(name).extension().string();
  return ext == ".png" || ext == ".svg";
}

json artifact_json(const store::ArtifactRecord& a, const std::string& stage_key) {
  return {{"name", std::to_string(a.id) + "/" + a.name},
          {"stage", stage_key},
          {"stage_id", std::to_string(a.stage_id)},
          {"kind", artifact_kind(a.name)},
          {"caption", a.name},
          {"size", a.size}};
}

json policy_json(const store::ExperimentRecord& e, const store::StageRecord& s) {
  const json c = json::parse(s.config);
  const std::string rep = c.value("representation", "?"), train = c.value("train_modality", "?");
  const std::string label =
      e.name + " #" + std::to_string(e.id) + ": " + c.value("algorithm", "?") + " on " + rep +
      (rep == train ? "" : " (" + train + ")") + ", " + c.value("env", "?") +
      (c.value("regime", "all") == "all" ? "" : ", " + c.value("regime", "")) + ", seed " +
      std::to_string(c.value("seed", 0));
  return {{"id", std::to_string(s.id)},
          {"experiment", std::to_string(e.id)},
          {"environment", c.value("env", "")},
          {"representation", rep},
          {"algorithm", c.value("algorithm", "")},
          {"regime", c.value("regime", "")},
          {"train_modality", train},
          {"seed", c.value("seed", 0)},
          {"label", label}};
}

}  // namespace gwrl::server
