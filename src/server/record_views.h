// The run store's records as the JSON of docs/api.md: stages, experiments, picture
// artifacts and trained policies, plus the digit ids the API uses for store rows.
// Pure functions of the records; pipeline_backend.cpp fetches them.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "experiment/service.h"
#include "experiment/time_left.h"
#include "store/records.h"

namespace gwrl::server {

using json = nlohmann::json;

// A store row id written as digits; none for anything else.
std::optional<int64_t> row_id(const std::string& text);

// A time since the epoch, null when unset (0).
json time_or_null(double t);

// `id_of_key` turns the stage's dependency keys into stage ids; `left` holds its time left.
json stage_json(const store::StageRecord& s, const std::map<std::string, int64_t>& id_of_key,
                const experiment::ExperimentTimeLeft& left);

// `time_left`: {seconds, unknown_stages, queue_bound}, or null once the experiment ended.
json experiment_json(const experiment::ExperimentSummary& s, const json& time_left);
json time_left_json(const experiment::ExperimentTimeLeft& t);

// Whether an artifact is a picture the dashboard shows (PNG, SVG).
bool is_picture(const std::string& name);
json artifact_json(const store::ArtifactRecord& a, const std::string& stage_key);

json policy_json(const store::ExperimentRecord& e, const store::StageRecord& s);

}  // namespace gwrl::server
