// Helpers every route handler shares: JSON responses and errors, strict parsing of
// request bodies and query parameters (bad input is a 400 naming the field, never a
// guess), and the exception barrier that keeps one bad request from hurting the server.
#pragma once

#include <httplib.h>

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <optional>
#include <string>

#include "server/api_backend.h"

namespace gwrl::server {

void send_json(httplib::Response& res, const json& body, int status = 200);
void send_error(httplib::Response& res, int status, const std::string& message,
                const std::string& field = "");

// Runs `handler`, turning ApiError into its status, bad JSON and std::invalid_argument
// into 400 and anything else into 500, each with a JSON {"error", "field"?} body.
httplib::Server::Handler guarded(
    std::function<void(const httplib::Request&, httplib::Response&)> handler);

// The request body as a JSON object whose keys are all in `allowed` (400 otherwise).
json parse_body_object(const httplib::Request& req, std::initializer_list<const char*> allowed);

// Refuses query parameters not in `allowed`.
void check_query_params(const httplib::Request& req, std::initializer_list<const char*> allowed);
// An integer query parameter in [lo, hi], `fallback` when absent.
int64_t query_int(const httplib::Request& req, const std::string& name, int64_t fallback,
                  int64_t lo, int64_t hi);
std::optional<std::string> query_string(const httplib::Request& req, const std::string& name);

// Ids and artifact names: letters, digits and "-_." (names may also contain "/"), never
// ".." or a leading "/", at most 200 characters. 400 otherwise.
void check_id(const std::string& id, const std::string& what);
void check_artifact_name(const std::string& name);

}  // namespace gwrl::server
