// Unit tests of the access policy (server/access_policy.h): Host allow-list, token
// sources, and the content-type / Origin / Sec-Fetch-Site rules for state changes.
#include "server/access_policy.h"

#include <gtest/gtest.h>

namespace gwrl::server {
namespace {

httplib::Request request(const std::string& method, const std::string& path,
                         httplib::Headers headers) {
  httplib::Request req;
  req.method = method;
  req.path = path;
  req.target = path;
  req.headers = std::move(headers);
  return req;
}

AccessPolicy open_policy() { return AccessPolicy({"", {}, "127.0.0.1", 8080}); }
AccessPolicy token_policy() { return AccessPolicy({"abc123", {"lab.example"}, "0.0.0.0", 8080}); }

TEST(AccessPolicy, HostAllowList) {
  const auto p = token_policy();
  for (const char* ok : {"localhost", "localhost:8080", "LOCALHOST:1", "app.localhost:8080",
                         "127.0.0.1:8080", "127.1.2.3", "[::1]:8080", "10.0.0.7:8080", "[fe80::1]",
                         "lab.example:8080", "0.0.0.0:8080"})
    EXPECT_TRUE(p.host_allowed(ok)) << ok;
  for (const char* bad : {"", "evil.example", "evil.example:8080", "localhost.evil.example",
                          "127.0.0.1.evil.example", "lab.example.evil", "[::1"})
    EXPECT_FALSE(p.host_allowed(bad)) << bad;
  EXPECT_TRUE(AccessPolicy({"", {"*"}, "127.0.0.1", 1}).host_allowed("anything.example"));
  EXPECT_TRUE(AccessPolicy({"", {}, "myhost", 1}).host_allowed("MyHost:1"));
}

TEST(AccessPolicy, RefusesForeignHostBeforeAnythingElse) {
  const auto v = open_policy().check(request("GET", "/api/health", {{"Host", "evil.example"}}));
  EXPECT_EQ(v.status, 403);
  EXPECT_NE(v.message.find("evil.example"), std::string::npos);
  EXPECT_EQ(open_policy().check(request("GET", "/api/health", {})).status, 403);  // no Host
}

TEST(AccessPolicy, StateChangesNeedJsonAndSameOrigin) {
  const auto p = open_policy();
  const httplib::Headers json = {{"Host", "127.0.0.1:8080"}, {"Content-Type", "application/json"}};
  EXPECT_EQ(p.check(request("POST", "/api/experiments", json)).status, 0);
  EXPECT_EQ(p.check(request("DELETE", "/api/experiments/x", json)).status, 0);
  auto with = [&](httplib::Headers extra) {
    httplib::Headers h = json;
    for (auto& [k, v] : extra) {
      h.erase(k);
      h.emplace(k, v);
    }
    return p.check(request("POST", "/api/experiments", h)).status;
  };
  EXPECT_EQ(with({{"Content-Type", "application/json; charset=utf-8"}}), 0);
  EXPECT_EQ(with({{"Content-Type", "Application/JSON"}}), 0);
  EXPECT_EQ(with({{"Content-Type", "text/plain"}}), 403);
  EXPECT_EQ(with({{"Content-Type", "application/x-www-form-urlencoded"}}), 403);
  EXPECT_EQ(with({{"Content-Type", "multipart/form-data; boundary=x"}}), 403);
  EXPECT_EQ(with({{"Content-Type", "text/plain; application/json"}}), 403);
  EXPECT_EQ(p.check(request("POST", "/api/experiments", {{"Host", "127.0.0.1:8080"}})).status, 403);
  EXPECT_EQ(with({{"Origin", "http://127.0.0.1:8080"}}), 0);
  EXPECT_EQ(with({{"Origin", "https://127.0.0.1:8080"}}), 0);  // behind a TLS proxy
  EXPECT_EQ(with({{"Origin", "http://evil.example"}}), 403);
  EXPECT_EQ(with({{"Origin", "http://127.0.0.1:9999"}}), 403);
  EXPECT_EQ(with({{"Origin", "null"}}), 403);
  EXPECT_EQ(with({{"Sec-Fetch-Site", "same-origin"}}), 0);
  EXPECT_EQ(with({{"Sec-Fetch-Site", "none"}}), 0);
  EXPECT_EQ(with({{"Sec-Fetch-Site", "same-site"}}), 403);
  EXPECT_EQ(with({{"Sec-Fetch-Site", "cross-site"}}), 403);
  // Reads need neither.
  EXPECT_EQ(p.check(request("GET", "/api/experiments",
                            {{"Host", "localhost:8080"}, {"Origin", "http://evil.example"}}))
                .status,
            0);
}

TEST(AccessPolicy, TokenFromBearerOrCookieOnly) {
  const auto p = token_policy();
  const httplib::Headers host = {{"Host", "10.0.0.7:8080"}};
  auto get = [&](const std::string& path, httplib::Headers extra, const std::string& query = "") {
    httplib::Headers h = host;
    h.insert(extra.begin(), extra.end());
    auto req = request("GET", path, h);
    req.target = path + query;
    return p.check(req);
  };
  EXPECT_EQ(get("/api/experiments", {}).status, 401);
  EXPECT_EQ(get("/api/experiments", {{"Authorization", "Bearer abc123"}}).status, 0);
  EXPECT_EQ(get("/api/experiments", {{"Authorization", "bearer abc123"}}).status, 0);
  EXPECT_EQ(get("/api/experiments", {{"Authorization", "Bearer abc124"}}).status, 401);
  EXPECT_EQ(get("/api/experiments", {{"Authorization", "Bearer abc1234"}}).status, 401);
  EXPECT_EQ(get("/api/experiments", {{"Authorization", "Basic abc123"}}).status, 401);
  EXPECT_EQ(get("/api/experiments", {{"Cookie", "a=1; gwrl_token_8080=abc123"}}).status, 0);
  EXPECT_EQ(get("/api/experiments", {{"Cookie", "gwrl_token_9090=abc123"}}).status, 401);
  EXPECT_EQ(get("/api/experiments", {{"Cookie", "gwrl_token_8080="}}).status, 401);
  // Health answers without one (container health checks) but still checks Host.
  EXPECT_EQ(get("/api/health", {}).status, 0);
  EXPECT_EQ(p.check(request("GET", "/api/health", {{"Host", "evil.example"}})).status, 403);
  // A page URL's ?token= is traded for an HttpOnly, SameSite=Strict cookie; an API URL's is not.
  const auto traded = get("/", {}, "?token=abc123");
  EXPECT_EQ(traded.status, 302);
  EXPECT_EQ(traded.redirect, "/");
  EXPECT_NE(traded.set_cookie.find("gwrl_token_8080=abc123"), std::string::npos);
  EXPECT_NE(traded.set_cookie.find("HttpOnly"), std::string::npos);
  EXPECT_NE(traded.set_cookie.find("SameSite=Strict"), std::string::npos);
  EXPECT_EQ(get("/", {}, "?token=wrong").status, 401);
  EXPECT_EQ(get("/api/experiments", {}, "?token=abc123").status, 401);
}

TEST(AccessPolicy, TokenHelpers) {
  EXPECT_TRUE(constant_time_equal("abc", "abc"));
  EXPECT_FALSE(constant_time_equal("abc", "abd"));
  EXPECT_FALSE(constant_time_equal("abc", "abcd"));
  EXPECT_FALSE(constant_time_equal("", ""));
  const std::string a = generate_token(), b = generate_token();
  EXPECT_EQ(a.size(), 48u);
  EXPECT_NE(a, b);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_TRUE(is_loopback_host("127.0.0.1"));
  EXPECT_TRUE(is_loopback_host("::1"));
  EXPECT_TRUE(is_loopback_host("localhost"));
  EXPECT_FALSE(is_loopback_host("0.0.0.0"));
  EXPECT_FALSE(is_loopback_host("192.168.1.2"));
}

TEST(AccessPolicy, SecurityHeaders) {
  const auto& h = security_headers();
  ASSERT_EQ(h.count("Content-Security-Policy"), 1u);
  const std::string csp = h.find("Content-Security-Policy")->second;
  EXPECT_NE(csp.find("default-src 'self'"), std::string::npos);
  EXPECT_NE(csp.find("frame-ancestors 'none'"), std::string::npos);
  EXPECT_EQ(csp.find("unsafe"), std::string::npos);
  EXPECT_EQ(h.find("X-Content-Type-Options")->second, "nosniff");
  EXPECT_EQ(h.find("Referrer-Policy")->second, "no-referrer");
}

}  // namespace
}  // namespace gwrl::server
