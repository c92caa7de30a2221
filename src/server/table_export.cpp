// CSV writers of the API's exports (see table_export.h).
#include "server/table_export.h"

#include <sstream>

#include "experiment/results.h"

namespace gwrl::server {
namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csv_cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return csv_field(v.get<std::string>());
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  return v.dump();  // numbers: the shortest text that reads back to the same value
}

}  // namespace

std::string json_rows_csv(const json& rows, const std::vector<std::string>& columns) {
  std::ostringstream os;
  for (size_t i = 0; i < columns.size(); ++i) os << (i ? "," : "") << csv_field(columns[i]);
  os << "\n";
  for (const auto& row : rows) {
    for (size_t i = 0; i < columns.size(); ++i) {
      const auto it = row.find(columns[i]);
      os << (i ? "," : "") << (it == row.end() ? "" : csv_cell(*it));
    }
    os << "\n";
  }
  return os.str();
}

json seed_row_json(const store::ResultRow& r) {
  json j = {{"environment", r.env},
            {"regime", r.regime},
            {"representation", r.model},
            {"algorithm", r.algorithm},
            {"train_modality", r.train_modality},
            {"test_modality", r.test_modality},
            {"setting", experiment::setting_of(r)},
            {"seed", r.seed},
            {"episodes", r.episodes},
            {"normalised_return", r.normalised_return},
            {"mean_return", r.mean_return},
            {"random_return", r.random_return},
            {"stage", std::to_string(r.stage_id)}};
  if (!r.sensor.empty()) j["level"] = r.level;  // a failing-sensor row's k, p or s
  return j;
}

const std::vector<std::string>& seed_row_columns() {
  static const std::vector<std::string> c = {
      "environment",   "regime",        "representation", "algorithm", "train_modality",
      "test_modality", "setting",       "seed",           "episodes",  "normalised_return",
      "mean_return",   "random_return", "stage",          "level"};
  return c;
}

std::string metrics_csv(const json& stages) {
  json rows = json::array();
  for (const auto& [stage, s] : stages.items())
    for (const auto& [name, points] : s.at("metrics").items())
      for (const auto& p : points)
        rows.push_back({{"stage", stage},
                        {"stage_key", s.value("key", "")},
                        {"metric", name},
                        {"step", p.at(0)},
                        {"value", p.at(1)}});
  return json_rows_csv(rows, {"stage", "stage_key", "metric", "step", "value"});
}

}  // namespace gwrl::server
