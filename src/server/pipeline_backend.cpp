// The ApiBackend of `gwrl serve` on the real pipeline: an experiment::ExperimentService
// (SQLite run store + job runner) under the data directory. Looks up the records a request
// names (404s), turns them into the JSON of docs/api.md (record_views.h), the launch
// form's overrides into a pipeline config and config errors into field-named 400s; store
// changes become events (change_publisher.h).
#include "server/pipeline_backend.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>

#include "experiment/config.h"
#include "experiment/presets.h"
#include "experiment/results.h"
#include "experiment/robustness_figure.h"
#include "experiment/service.h"
#include "experiment/slurm_launcher.h"
#include "experiment/stage_record.h"
#include "experiment/stages.h"
#include "experiment/time_left.h"
#include "server/change_publisher.h"
#include "server/latent_explorer.h"
#include "server/launch_form.h"
#include "server/live_episode.h"
#include "server/record_views.h"
#include "server/table_export.h"
#include "server/view_cache.h"
#include "server/web_assets.h"

namespace gwrl::server {
namespace {

namespace fs = std::filesystem;
using experiment::ExperimentService;

class PipelineBackend : public ApiBackend {
 public:
  explicit PipelineBackend(const BackendOptions& options)
      : run_(options.run_experiments), default_executor_(options.executor) {
    experiment::ServiceOptions so;
    so.data_dir = options.data_dir;
    so.concurrency = options.jobs;
    so.jobs_in_flight = options.jobs_in_flight;
    so.executor = options.executor;
    so.resume_interrupted = true;
    service_ = std::make_unique<ExperimentService>(so);
    data_dir_ = fs::weakly_canonical(fs::absolute(options.data_dir));
    publisher_ = std::make_unique<ChangePublisher>(
        *service_, [this](const store::ExperimentRecord& e) { return experiment_view(e); },
        [this](const std::string& type, const json& data) { publish(type, data); });
  }

  ~PipelineBackend() override {
    publisher_.reset();
    service_.reset();
  }

  json options() override {
    json o = launch_form_options();
    o["executor"] = executor_form(experiment::slurm_tools_found(), default_executor_);
    return o;
  }

  json list_experiments() override {
    json out = json::array();
    for (const auto& e : service_->list()) out.push_back(experiment_view(e));
    return out;
  }

  json create_experiment(const json& request) override {
    const json config = build_config(request);  // ApiError on bad overrides
    try {
      const int64_t id = service_->create(config, run_);
      return experiment_view(id);
    } catch (const experiment::ConfigError& e) {
      throw ApiError(400, e.field + ": " + e.message, form_field(e.field, request));
    } catch (const experiment::ExecutorUnavailable& e) {
      // Its executor cannot be used by this server (slurm without sbatch): nothing stored.
      throw ApiError(400, std::string("config.executor.kind: ") + e.what(), "config.executor.kind");
    }
  }

  json estimate(const json& request) override {
    const json config = build_config(request);  // ApiError on bad overrides
    std::vector<experiment::StageSpec> specs;
    try {
      specs = experiment::expand_stages(experiment::parse_config(config));
    } catch (const experiment::ConfigError& e) {
      throw ApiError(400, e.field + ": " + e.message, form_field(e.field, request));
    }
    std::vector<store::StageRecord> records;
    for (const auto& s : specs) {
      store::StageRecord r = experiment::pending_stage_record(s);
      r.id = int64_t(records.size()) + 1;
      records.push_back(r);
    }
    const auto costs = stage_costs();
    const int slots = service_->parallel_stages_of(config.value("executor", json::object()));
    const auto t = experiment::experiment_time_left(records, costs, slots, store::now_seconds());
    int reused = 0;
    for (const auto& r : records) reused += costs.estimate(r) == std::optional<double>(0.0);
    return {{"seconds", t.seconds},
            {"unknown_stages", t.unknown},
            {"queue_bound", t.queue_bound},
            {"stages", records.size()},
            {"reused", reused},
            {"timed_stages", costs.size()},
            {"concurrency", slots > 0 ? json(slots) : json(nullptr)}};
  }

  json get_experiment(const std::string& id) override { return experiment_view(experiment_id(id)); }

  json cancel_experiment(const std::string& id) override {
    const int64_t eid = experiment_id(id);
    const auto e = service_->get(eid);
    if (store::experiment_ended(e->status))
      throw ApiError(409, "experiment " + id + " has already ended (" + e->status + ")");
    service_->cancel(eid);
    return experiment_view(eid);
  }

  void remove_experiment(const std::string& id) override {
    const int64_t eid = experiment_id(id);
    try {
      service_->remove(eid);
    } catch (const std::runtime_error& e) {
      throw ApiError(409, e.what());
    }
  }

  json stages(const std::string& id) override {
    const uint64_t version = service_->version();  // before reading: a change after only ages it
    const int64_t eid = experiment_id(id);
    const auto e = service_->get(eid);
    if (!e) throw ApiError(404, "no experiment '" + id + "'", "experiment");
    return views_.get("stages/" + std::to_string(eid), std::to_string(version), active(e->status),
                      [&] {
                        const auto records = service_->stages(eid);
                        std::map<std::string, int64_t> id_of_key;
                        for (const auto& s : records) id_of_key[s.key] = s.id;
                        const auto left = time_left(eid, records);
                        json out = json::array();
                        for (const auto& s : records) out.push_back(stage_json(s, id_of_key, left));
                        return out;
                      });
  }

  json metrics(const std::string& id, const std::string& stage, bool full) override {
    json out = json::object();
    for (const auto& s : chosen_stages(id, stage))
      out[std::to_string(s.id)] = stage_metrics(metrics_source(s), full);
    return out;
  }

  std::string metrics_csv(const std::string& id, const std::string& stage) override {
    json stages = json::object();
    for (const auto& s : chosen_stages(id, stage))
      stages[std::to_string(s.id)] = {{"key", s.key},
                                      {"metrics", stage_metrics(metrics_source(s), true)}};
    return server::metrics_csv(stages);
  }

  json evaluation(const std::string& id, const std::string& stage) override {
    const int64_t eid = experiment_id(id);
    const auto s = stage_named(stage);
    if (!s || s->experiment_id != eid)
      throw ApiError(404, "experiment " + id + " has no stage '" + stage + "'", "stage");
    for (const auto& a : service_->artifacts(s->id)) {
      if (a.name != "eval.json") continue;
      const fs::path file = fs::weakly_canonical(service_->artifact_file(a));
      const auto rel = file.lexically_relative(data_dir_);
      std::ifstream in(file);
      if (rel.empty() || *rel.begin() == ".." || !in) break;
      const json j = json::parse(in, nullptr, false);
      if (j.is_discarded() || !j.is_object())
        throw ApiError(500, "the evaluation file of stage " + stage + " is not a JSON object");
      return j;
    }
    throw ApiError(404, "stage " + stage + " has no evaluation (yet)", "stage");
  }

  json artifacts(const std::string& id) override {
    const int64_t eid = experiment_id(id);
    std::map<int64_t, std::string> stage_key;
    for (const auto& s : service_->stages(eid)) stage_key[s.id] = s.key;
    json out = json::array();
    for (const auto& a : service_->experiment_artifacts(eid)) {
      if (!is_picture(a.name)) continue;
      out.push_back(artifact_json(a, stage_key[a.stage_id]));
    }
    return out;
  }

  Blob artifact(const std::string& id, const std::string& name) override {
    const int64_t eid = experiment_id(id);
    const auto slash = name.find('/');
    const auto missing =
        ApiError(404, "experiment " + id + " has no artifact '" + name + "'", "artifact");
    if (slash == std::string::npos) throw missing;
    const auto aid = row_id(name.substr(0, slash));
    if (!aid) throw missing;
    const auto a = service_->artifact(*aid);
    if (!a || a->name != name.substr(slash + 1)) throw missing;
    const auto s = service_->stage(a->stage_id);
    if (!s || s->experiment_id != eid) throw missing;
    // The path comes from the store, but check it stays inside the data directory anyway.
    const fs::path file = fs::weakly_canonical(service_->artifact_file(*a));
    const auto rel = file.lexically_relative(data_dir_);
    if (rel.empty() || *rel.begin() == "..") throw missing;
    std::ifstream in(file, std::ios::binary);
    if (!in) throw ApiError(404, "the file of artifact '" + name + "' is gone", "artifact");
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return {bytes.str(), mime_for_path(file.string())};
  }

  json results(const std::string& id) override {
    const int64_t eid = experiment_id(id);
    const auto e = service_->get(eid);
    json rows = json::array(), robustness = json::array(), figures = json::array();
    const auto aggs = experiment::aggregate_results(service_->results(eid));
    std::set<std::pair<std::string, std::string>> pairs;
    for (const auto& a : aggs) {
      json row = experiment::aggregate_json(a, "environment", "representation");
      if (!a.robustness()) {
        row.erase("level");  // Figure 3's bars
        rows.push_back(row);
        continue;
      }
      row["label"] = experiment::setting_label(a.setting, a.level);
      robustness.push_back(row);
      pairs.insert({a.env, a.algorithm});
    }
    for (const auto& [env, algo] : pairs)
      figures.push_back({{"environment", env},
                         {"algorithm", algo},
                         {"svg", experiment::robustness_svg(aggs, env, algo)}});
    return {{"experiment", id},
            {"complete", e->status == "done"},
            {"rows", rows},
            {"robustness", robustness},
            {"robustness_figures", figures}};
  }

  std::string results_csv(const std::string& id) override {
    const json r = results(id);
    json rows = r["rows"];  // Figure 3's bars, then the failing-sensor ones (with a level)
    for (const auto& row : r["robustness"]) rows.push_back(row);
    return json_rows_csv(rows, {"environment", "regime", "representation", "algorithm",
                                "train_modality", "test_modality", "setting", "seeds", "mean",
                                "ci_low", "ci_high", "mean_return", "random_return", "level"});
  }

  json seed_results(const std::string& id) override {
    const int64_t eid = experiment_id(id);
    const auto e = service_->get(eid);
    json rows = json::array();
    for (const auto& r : service_->results(eid)) rows.push_back(seed_row_json(r));
    return {{"experiment", id}, {"complete", e->status == "done"}, {"rows", rows}};
  }

  std::string seed_results_csv(const std::string& id) override {
    return json_rows_csv(seed_results(id)["rows"], seed_row_columns());
  }

  json latent_item(const std::string& id, const std::string& stage, int64_t item) override {
    return explorer_.encode_item(model_stage(id, stage), item);
  }

  json latent_decode(const std::string& id, const std::string& stage,
                     const json& request) override {
    return explorer_.decode(model_stage(id, stage), request);
  }

  json policies() override {
    json out = json::array();
    for (const auto& e : service_->list())
      for (const auto& s : service_->stages(e.id)) {
        if (s.kind != "policy" || s.status != "done") continue;
        out.push_back(policy_json(e, s));
      }
    return out;
  }

  std::unique_ptr<EpisodeSession> start_episode(const json& request) override {
    const std::string policy = request["policy"];
    const std::string modality = request["modality"];
    if (modality != "attr" && modality != "v")
      throw ApiError(400, "modality must be \"attr\" or \"v\", got \"" + modality + "\"",
                     "modality");
    const auto s = stage_named(policy);
    if (!s || s->kind != "policy" || s->status != "done")
      throw ApiError(404, "no trained policy '" + policy + "'", "policy");
    // The policy's inputs (VAE, GW or AVAE) by role, as output directories.
    std::map<std::string, fs::path> inputs;
    std::map<std::string, int64_t> id_of_key;
    for (const auto& other : service_->stages(s->experiment_id)) id_of_key[other.key] = other.id;
    const json roles = json::parse(s->deps);
    for (const auto& [role, key] : roles.items()) {
      const auto in = service_->stage(id_of_key.at(key.get<std::string>()));
      inputs[role] = data_dir_ / in->dir;
    }
    LiveEpisodeSpec spec;
    spec.policy_id = policy;
    spec.policy_dir = data_dir_ / s->dir;
    spec.config = json::parse(s->config);
    spec.inputs = inputs;
    spec.modality = modality;
    spec.seed = request.value("seed", uint64_t(0));
    return make_live_episode(spec);
  }

  void set_event_sink(EventSink sink) override {
    std::lock_guard lock(sink_mutex_);
    sink_ = std::move(sink);
  }

 private:
  int64_t experiment_id(const std::string& text) {
    const auto id = row_id(text);
    if (!id || !service_->get(*id))
      throw ApiError(404, "no experiment '" + text + "'", "experiment");
    return *id;
  }

  // The stage whose id `text` is (none when it names no stage).
  std::optional<store::StageRecord> stage_named(const std::string& text) {
    const auto id = row_id(text);
    return id ? service_->stage(*id) : std::nullopt;
  }

  // The store's measured stage times, re-read every few seconds (they change only when a
  // stage finishes; the store's version moves with every progress report).
  experiment::StageCosts stage_costs() {
    std::lock_guard lock(costs_mutex_);
    const double now = store::now_seconds();
    if (now - costs_read_at_ > 5) {
      experiment::StageCosts fresh;
      for (const auto& e : service_->list())
        for (const auto& s : service_->stages(e.id)) fresh.add(s);
      costs_ = std::move(fresh);
      costs_read_at_ = now;
    }
    return costs_;
  }

  experiment::ExperimentTimeLeft time_left(int64_t id,
                                           const std::vector<store::StageRecord>& stages) {
    return experiment::experiment_time_left(stages, stage_costs(), service_->parallel_stages(id),
                                            store::now_seconds());
  }

  static bool active(const std::string& status) {
    return status == "running" || status == "pending";
  }

  json experiment_view(int64_t id) {
    const uint64_t version = service_->version();
    const auto e = service_->get(id);
    if (!e) throw ApiError(404, "no experiment '" + std::to_string(id) + "'", "experiment");
    return experiment_view(*e, version);
  }

  // Kept (view_cache.h) by the store's version; an ended experiment's rows change only
  // with its own record (a new start sets it running), so its view is kept by the record.
  json experiment_view(const store::ExperimentRecord& e,
                       std::optional<uint64_t> version = std::nullopt) {
    const uint64_t v = version ? *version : service_->version();
    const bool ended = store::experiment_ended(e.status);
    std::ostringstream stamp;
    stamp.precision(17);
    stamp << e.status << '|' << e.name << '|' << e.config_hash << '|' << e.created_at << '|'
          << e.started_at << '|' << e.finished_at << '|' << e.error << '|' << e.executor;
    if (!ended) stamp << "|v" << v;
    return views_.get("experiment/" + std::to_string(e.id), stamp.str(), active(e.status), [&] {
      const auto s = service_->summary(e.id);
      return experiment_json(s, active(s.experiment.status)
                                    ? time_left_json(time_left(e.id, service_->stages(e.id)))
                                    : json());
    });
  }

  // A finished model stage of experiment `id` and the directories of its inputs.
  ModelStage model_stage(const std::string& id, const std::string& stage) {
    const int64_t eid = experiment_id(id);
    const auto s = stage_named(stage);
    if (!s || s->experiment_id != eid || (s->kind != "vae" && s->kind != "gw" && s->kind != "avae"))
      throw ApiError(404, "experiment " + id + " has no vae, gw or avae stage '" + stage + "'",
                     "stage");
    if (s->status != "done")
      throw ApiError(409, "stage " + stage + " has not finished (" + s->status + ")", "stage");
    ModelStage m{stage, s->kind, data_dir_ / s->dir, {}, {}};
    std::map<std::string, std::string> dir_of_key;
    for (const auto& other : service_->stages(eid)) dir_of_key[other.key] = other.dir;
    const json roles = json::parse(s->deps);
    for (const auto& [role, key] : roles.items()) {
      const fs::path dir = data_dir_ / dir_of_key[key.get<std::string>()];
      if (role == "dataset") m.dataset_dir = dir;
      if (role == "vae") m.vae_dir = dir;
    }
    return m;
  }

  // The experiment's stages, or only `stage` (404 when it is not one of them).
  std::vector<store::StageRecord> chosen_stages(const std::string& id, const std::string& stage) {
    std::vector<store::StageRecord> out;
    for (const auto& s : service_->stages(experiment_id(id)))
      if (stage.empty() || std::to_string(s.id) == stage) out.push_back(s);
    if (!stage.empty() && out.empty())
      throw ApiError(404, "experiment " + id + " has no stage '" + stage + "'", "stage");
    return out;
  }

  // The stage whose points are a stage's curves: itself, or for a reused output (cached) the
  // newest stage that computed it (the same hash, done, not cached), since a reused stage
  // records none of its own.
  int64_t metrics_source(const store::StageRecord& s) {
    if (!s.cached) return s.id;
    return service_->store().stage_that_computed(s.hash).value_or(s.id);
  }

  json stage_metrics(int64_t stage_id, bool full) {
    std::map<std::string, json> series;
    for (const auto& m : service_->metrics(stage_id, 0, 10000000))
      series[m.name].push_back({m.step, m.value});
    json out = json::object();
    // Long series are thinned to about 2000 points (keeping the last) for the charts.
    for (auto& [name, points] : series) {
      const size_t n = points.size(), stride = !full && n > 2000 ? (n + 1999) / 2000 : 1;
      json kept = json::array();
      for (size_t i = 0; i < n; ++i)
        if (i % stride == 0 || i + 1 == n) kept.push_back(points[i]);
      out[name] = kept;
    }
    return out;
  }

  void publish(const std::string& type, const json& data) {
    std::lock_guard lock(sink_mutex_);
    if (sink_) sink_(type, data);
  }

  bool run_ = true;
  json default_executor_;
  LatentExplorer explorer_;
  std::mutex costs_mutex_;
  experiment::StageCosts costs_;
  double costs_read_at_ = -1e9;
  std::unique_ptr<ExperimentService> service_;
  fs::path data_dir_;
  std::mutex sink_mutex_;
  EventSink sink_;
  ViewCache views_;
  std::unique_ptr<ChangePublisher> publisher_;  // after service_: it watches the service
};

}  // namespace

std::unique_ptr<ApiBackend> make_pipeline_backend(const BackendOptions& options) {
  return std::make_unique<PipelineBackend>(options);
}

}  // namespace gwrl::server
