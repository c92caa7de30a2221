// JSON responses, strict request parsing and the per-request exception barrier.
#include "server/http_util.h"

#include <algorithm>
#include <charconv>
#include <exception>

namespace gwrl::server {

void send_json(httplib::Response& res, const json& body, int status) {
  res.status = status;
  res.set_header("Cache-Control", "no-store");
  // Error messages echo request bytes (a method, a Host) that need not be UTF-8; dump()
  // would throw on them (found by tests/fuzz/fuzz_router: the process terminated).
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

void send_error(httplib::Response& res, int status, const std::string& message,
                const std::string& field) {
  json body = {{"error", message}, {"status", status}};
  if (!field.empty()) body["field"] = field;
  send_json(res, body, status);
}

httplib::Server::Handler guarded(
    std::function<void(const httplib::Request&, httplib::Response&)> handler) {
  return [handler = std::move(handler)](const httplib::Request& req, httplib::Response& res) {
    try {
      handler(req, res);
    } catch (const ApiError& e) {
      send_error(res, e.status, e.what(), e.field);
    } catch (const json::exception& e) {
      send_error(res, 400, std::string("bad JSON: ") + e.what());
    } catch (const std::invalid_argument& e) {
      send_error(res, 400, e.what());
    } catch (const std::out_of_range& e) {
      send_error(res, 400, e.what());
    } catch (const std::exception& e) {
      send_error(res, 500, std::string("internal error: ") + e.what());
    } catch (...) {
      send_error(res, 500, "internal error");
    }
  };
}

json parse_body_object(const httplib::Request& req, std::initializer_list<const char*> allowed) {
  if (req.body.empty()) throw ApiError(400, "the request needs a JSON object body");
  json body;
  try {
    body = json::parse(req.body);
  } catch (const json::parse_error& e) {
    throw ApiError(400, std::string("malformed JSON: ") + e.what());
  }
  if (!body.is_object()) throw ApiError(400, "the request body must be a JSON object");
  for (const auto& item : body.items()) {
    const std::string& key = item.key();  // (clang 14 cannot capture structured bindings)
    const bool known =
        std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; });
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
      throw ApiError(400, "unknown field '" + key + "' (known: " + list + ")", key);
    }
  }
  return body;
}

// Only the URL's query: httplib also merges form-encoded bodies into req.params.
httplib::Params url_query(const httplib::Request& req) {
  httplib::Params query;
  const auto mark = req.target.find('?');
  if (mark != std::string::npos)
    httplib::detail::parse_query_text(req.target.substr(mark + 1), query);
  return query;
}

void check_query_params(const httplib::Request& req, std::initializer_list<const char*> allowed) {
  for (const auto& param : url_query(req)) {
    const std::string& key = param.first;
    const bool known =
        std::any_of(allowed.begin(), allowed.end(), [&](const char* a) { return key == a; });
    if (!known) throw ApiError(400, "unknown query parameter '" + key + "'", key);
  }
}

int64_t query_int(const httplib::Request& req, const std::string& name, int64_t fallback,
                  int64_t lo, int64_t hi) {
  const auto query = url_query(req);
  const auto it = query.find(name);
  if (it == query.end()) return fallback;
  const std::string text = it->second;
  int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size())
    throw ApiError(400, "'" + name + "' must be an integer, got '" + text + "'", name);
  if (value < lo || value > hi)
    throw ApiError(400,
                   "'" + name + "' must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                       "], got " + text,
                   name);
  return value;
}

std::optional<std::string> query_string(const httplib::Request& req, const std::string& name) {
  const auto query = url_query(req);
  const auto it = query.find(name);
  if (it == query.end()) return std::nullopt;
  return it->second;
}

namespace {

bool id_char(char c, bool allow_slash) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
         c == '_' || c == '.' || (allow_slash && c == '/');
}

void check_name(const std::string& name, const std::string& what, bool allow_slash) {
  const bool ok =
      !name.empty() && name.size() <= 200 && name.front() != '/' && name.front() != '.' &&
      name.find("..") == std::string::npos &&
      std::all_of(name.begin(), name.end(), [&](char c) { return id_char(c, allow_slash); });
  if (!ok) throw ApiError(400, "invalid " + what + " '" + name + "'", what);
}

}  // namespace

void check_id(const std::string& id, const std::string& what) { check_name(id, what, false); }
void check_artifact_name(const std::string& name) { check_name(name, "artifact", true); }

}  // namespace gwrl::server
