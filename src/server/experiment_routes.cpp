// /api/options, /api/experiments/... and /api/policies: thin JSON wrappers around the
// ApiBackend; ids and names are checked here, everything else by the backend.
#include <httplib.h>

#include "server/http_server.h"
#include "server/http_util.h"
#include "server/httpd.h"

namespace gwrl::server {

namespace {
using Req = httplib::Request;
using Res = httplib::Response;

std::string experiment_id(const Req& req) {
  const std::string id = req.matches[1];
  check_id(id, "experiment");
  return id;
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
  http_->Get(R"(/api/experiments/([^/]+)/metrics)", guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {"stage"});
               const std::string id = experiment_id(req);
               const auto stage = query_string(req, "stage");
               if (stage) check_id(*stage, "stage");
               send_json(res, {{"metrics", b.metrics(id, stage.value_or(""))}});
             }));
  http_->Get(R"(/api/experiments/([^/]+)/stages/([^/]+)/evaluation)",
             guarded([&b](const Req& req, Res& res) {
               check_query_params(req, {});
               const std::string id = experiment_id(req);
               const std::string stage = req.matches[2];
               check_id(stage, "stage");
               send_json(res, {{"stage", stage}, {"evaluation", b.evaluation(id, stage)}});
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
               const std::string csv = b.results_csv(id);
               res.set_header("Content-Disposition",
                              "attachment; filename=\"gwrl-" + id + "-results.csv\"");
               res.set_header("Cache-Control", "no-store");
               res.set_content(csv, "text/csv; charset=utf-8");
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
