// /api/options, /api/experiments/... and /api/policies: thin JSON wrappers around the
// ApiBackend; ids and names are checked here, everything else by the backend.
#include <httplib.h>

#include "server/http_server.h"
#include "server/http_util.h"
#include "server/httpd.h"
#include "server/rate_limit.h"

namespace gwrl::server {

namespace {
using Req = httplib::Request;
using Res = httplib::Response;

std::string experiment_id(const Req& req) {
  const std::string id = req.matches[1];
  check_id(id, "experiment");
  return id;
}

// A file to save rather than show: `name` is the suggested file name.
void send_download(Res& res, const std::string& body, const std::string& mime,
                   const std::string& name) {
  res.set_header("Content-Disposition", "attachment; filename=\"" + name + "\"");
  res.set_header("Cache-Control", "no-store");
  res.set_content(body, mime);
}

const char* kCsv = "text/csv; charset=utf-8";

// ?stage=ID, checked; empty when absent.
std::string stage_param(const Req& req) {
  const auto stage = query_string(req, "stage");
  if (stage) check_id(*stage, "stage");
  return stage.value_or("");
}

bool flag_param(const Req& req, const std::string& name) {
  const auto v = query_string(req, name);
  if (!v || *v == "false" || *v == "0") return false;
  if (*v == "true" || *v == "1" || v->empty()) return true;
  throw ApiError(400, "'" + name + "' must be true or false, got '" + *v + "'", name);
}
}  // namespace

void HttpServer::add_experiment_routes() {
  auto& b = backend_;
  http_->Get("/api/options", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               send_json(res, b.options());
             }));
  http_->Get("/api/experiments", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               send_json(res, {{"experiments", b.list_experiments()}});
             }));
  http_->Post("/api/experiments", guarded([&b](const Req& req, Res& res) {
                check_query_params(req, {});
                const json body = parse_body_object(req, {"name", "preset", "config"});
                if (body.contains("name") && !body["name"].is_string())
                  throw ApiError(400, "'name' must be a string", "name");
                if (body.contains("preset") && !body["preset"].is_string())
                  throw ApiError(400, "'preset' must be a string", "preset");
                if (body.contains("config") && !body["config"].is_object())
                  throw ApiError(400, "'config' must be an object", "config");
                send_json(res, b.create_experiment(body), 201);
              }));
  http_->Post("/api/estimate", guarded([&b](const Req& req, Res& res) {
                check_query_params(req, {});
                const json body = parse_body_object(req, {"name", "preset", "config"});
                if (body.contains("preset") && !body["preset"].is_string())
                  throw ApiError(400, "'preset' must be a string", "preset");
                if (body.contains("config") && !body["config"].is_object())
                  throw ApiError(400, "'config' must be an object", "config");
                send_json(res, b.estimate(body));
              }));
  http_->Get(R"(/api/experiments/([^/]+))", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               send_json(res, b.get_experiment(experiment_id(req)));
             }));
  http_->Post(R"(/api/experiments/([^/]+)/cancel)", guarded([&b](const Req& req, Res& res) {
                check_query_params(req, {});
                if (!req.body.empty()) parse_body_object(req, {});
                send_json(res, b.cancel_experiment(experiment_id(req)));
              }));
  http_->Delete(R"(/api/experiments/([^/]+))", guarded([&b](const Req& req, Res& res) {
                  check_query_params(req, {});
                  const std::string id = experiment_id(req);
                  b.remove_experiment(id);
                  send_json(res, {{"removed", id}});
                }));
  http_->Get(R"(/api/experiments/([^/]+)/stages)", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               send_json(res, {{"stages", b.stages(experiment_id(req))}});
             }));
  http_->Get(
      R"(/api/experiments/([^/]+)/metrics)", guarded([&b](const Req& req, Res& res) {
        check_query_params(req, {"stage", "full"});
        const std::string id = experiment_id(req);
        send_json(res, {{"metrics", b.metrics(id, stage_param(req), flag_param(req, "full"))}});
      }));
  http_->Get(R"(/api/experiments/([^/]+)/metrics\.csv)", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {"stage"});
               const std::string id = experiment_id(req), stage = stage_param(req);
               send_download(
                   res, b.metrics_csv(id, stage), kCsv,
                   "gwrl-" + id + (stage.empty() ? "" : "-stage" + stage) + "-metrics.csv");
             }));
  http_->Get(R"(/api/experiments/([^/]+)/stages/([^/]+)/evaluation)",
             guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               const std::string id = experiment_id(req);
               const std::string stage = req.matches[2];
               check_id(stage, "stage");
               send_json(res, {{"stage", stage}, {"evaluation", b.evaluation(id, stage)}});
             }));
  // Latent traversals: each slider move is one decode, so they share a rate limit
  // (a page sends at most one per frame and one at a time; a script gets 429s).
  auto limit = std::make_shared<RateLimit>(120, 40);
  auto take = [limit](Res& res) {
    if (limit->take()) return;
    res.set_header("Retry-After", "1");
    throw ApiError(429, "too many latent requests: at most 120 a second");
  };
  http_->Get(R"(/api/experiments/([^/]+)/stages/([^/]+)/latents)",
             guarded([&b, take](const Req& req, Res& res) {
               check_query_params(req, {"item"});
               const std::string id = experiment_id(req), stage = req.matches[2];
               check_id(stage, "stage");
               const int64_t item = query_int(req, "item", 0, 0, int64_t(1) << 40);
               take(res);
               send_json(res, b.latent_item(id, stage, item));
             }));
  http_->Post(R"(/api/experiments/([^/]+)/stages/([^/]+)/decode)",
              guarded([&b, take](const Req& req, Res& res) {
                check_query_params(req, {});
                const std::string id = experiment_id(req), stage = req.matches[2];
                check_id(stage, "stage");
                const json body = parse_body_object(req, {"space", "latent"});
                take(res);
                send_json(res, b.latent_decode(id, stage, body));
              }));
  http_->Get(R"(/api/experiments/([^/]+)/artifacts)", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               send_json(res, {{"artifacts", b.artifacts(experiment_id(req))}});
             }));
  http_->Get(R"(/api/experiments/([^/]+)/artifacts/(.+))", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               const std::string id = experiment_id(req);
               const std::string name = req.matches[2];
               check_artifact_name(name);
               const Blob blob = b.artifact(id, name);
               res.set_header("Cache-Control", "max-age=3600");
               res.set_content(blob.bytes, blob.mime);
             }));
  http_->Get(R"(/api/experiments/([^/]+)/results)", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               send_json(res, b.results(experiment_id(req)));
             }));
  http_->Get(R"(/api/experiments/([^/]+)/results\.csv)", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               const std::string id = experiment_id(req);
               send_download(res, b.results_csv(id), kCsv, "gwrl-" + id + "-results.csv");
             }));
  http_->Get(R"(/api/experiments/([^/]+)/results/seeds)", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               send_json(res, b.seed_results(experiment_id(req)));
             }));
  http_->Get(R"(/api/experiments/([^/]+)/results/seeds\.csv)",
             guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               const std::string id = experiment_id(req);
               send_download(res, b.seed_results_csv(id), kCsv, "gwrl-" + id + "-seeds.csv");
             }));
  http_->Get("/api/policies", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {"experiment"});
               json list = b.policies();
               if (const auto filter = query_string(req, "experiment")) {
                 const std::string id = *filter;
                 check_id(id, "experiment");
                 b.get_experiment(id);  // 404 for an unknown one
                 json kept = json::array();
                 for (const auto& p : list)
                   if (p.value("experiment", "") == id) kept.push_back(p);
                 list = kept;
               }
               send_json(res, {{"policies", list}});
             }));
}

}  // namespace gwrl::server
