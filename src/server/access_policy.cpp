// Host allow-list, token and cross-site checks; Jupyter's token convention (a ?token= URL
// traded for an HttpOnly cookie, or Authorization: Bearer) and the Fetch Metadata /
// Origin rules OWASP recommends for CSRF. docs/security.md has the reasoning.
#include "server/access_policy.h"

#include <arpa/inet.h>
#include <sys/random.h>

#include <algorithm>
#include <cctype>
#include <stdexcept>

namespace gwrl::server {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

// "name:port", "[v6]:port", "name" -> the name (v6 without brackets), lower case.
std::string host_name(const std::string& host_header) {
  const std::string h = lower(trim(host_header));
  if (!h.empty() && h.front() == '[') {
    const auto close = h.find(']');
    return close == std::string::npos ? "" : h.substr(1, close - 1);
  }
  const auto colon = h.find(':');
  return colon == std::string::npos ? h : h.substr(0, colon);
}

bool is_ip_literal(const std::string& name) {
  unsigned char buf[16];
  return inet_pton(AF_INET, name.c_str(), buf) == 1 || inet_pton(AF_INET6, name.c_str(), buf) == 1;
}

bool state_changing(const std::string& method) {
  return method != "GET" && method != "HEAD" && method != "OPTIONS";
}

// The media type of a Content-Type header, without parameters, lower case.
std::string media_type(const std::string& content_type) {
  return lower(trim(content_type.substr(0, content_type.find(';'))));
}

// The value of one cookie in a Cookie header ("a=1; b=2").
std::string cookie_value(const std::string& header, const std::string& name) {
  size_t pos = 0;
  while (pos < header.size()) {
    const size_t end = std::min(header.find(';', pos), header.size());
    const std::string pair = trim(header.substr(pos, end - pos));
    const size_t eq = pair.find('=');
    if (eq != std::string::npos && pair.substr(0, eq) == name) return pair.substr(eq + 1);
    pos = end + 1;
  }
  return "";
}

// The URL's own ?token= (httplib also merges form bodies into req.params).
std::string query_token(const httplib::Request& req) {
  const auto mark = req.target.find('?');
  if (mark == std::string::npos) return "";
  httplib::Params query;
  httplib::detail::parse_query_text(req.target.substr(mark + 1), query);
  const auto it = query.find("token");
  return it == query.end() ? "" : it->second;
}

AccessVerdict refused(int status, std::string message) {
  AccessVerdict v;
  v.status = status;
  v.message = std::move(message);
  return v;
}

bool is_api(const std::string& path) { return path == "/api" || path.rfind("/api/", 0) == 0; }

}  // namespace

AccessPolicy::AccessPolicy(AccessOptions options) : options_(std::move(options)) {
  for (auto& h : options_.allowed_hosts) h = lower(trim(h));
}

std::string AccessPolicy::cookie_name() const {
  return "gwrl_token_" + std::to_string(options_.port);
}

bool AccessPolicy::host_allowed(const std::string& host_header) const {
  const std::string name = host_name(host_header);
  if (name.empty()) return false;
  // A rebinding page reaches us under its own DNS name; an address typed into the URL bar
  // cannot be rebound, so every IP literal (the bound one, the LAN one of a container) is fine.
  if (is_loopback_host(name) || is_ip_literal(name)) return true;
  if (name == lower(options_.bound_host)) return true;
  return std::any_of(options_.allowed_hosts.begin(), options_.allowed_hosts.end(),
                     [&](const std::string& a) { return a == "*" || a == name; });
}

bool AccessPolicy::token_presented(const httplib::Request& req) const {
  const std::string& token = options_.token;
  const std::string auth = req.get_header_value("Authorization");
  if (auth.size() > 7 && lower(auth.substr(0, 7)) == "bearer " &&
      constant_time_equal(trim(auth.substr(7)), token))
    return true;
  for (size_t i = 0; i < req.get_header_value_count("Cookie"); ++i)
    if (constant_time_equal(cookie_value(req.get_header_value("Cookie", i), cookie_name()), token))
      return true;
  return false;
}

AccessVerdict AccessPolicy::check(const httplib::Request& req) const {
  if (!host_allowed(req.get_header_value("Host")))
    return refused(403, "Host '" + req.get_header_value("Host") +
                            "' is not allowed (DNS rebinding guard); start the server with "
                            "--allowed-hosts NAME to serve it under that name");

  if (requires_token() && req.path != "/api/health" && !token_presented(req)) {
    const std::string offered = query_token(req);
    if (!offered.empty() && req.method == "GET" && !is_api(req.path) &&
        constant_time_equal(offered, options_.token)) {
      // Jupyter's convention: the printed URL's token becomes a cookie the page never sees.
      AccessVerdict v = refused(302, "");
      v.redirect = req.path;
      v.set_cookie = cookie_name() + "=" + options_.token + "; Path=/; HttpOnly; SameSite=Strict";
      return v;
    }
    return refused(401,
                   "this server needs its token: open the URL with ?token=... that "
                   "`gwrl serve` printed, or send 'Authorization: Bearer TOKEN'");
  }

  if (state_changing(req.method)) {
    if (media_type(req.get_header_value("Content-Type")) != "application/json")
      return refused(403, "a " + req.method + " request needs 'Content-Type: application/json'");
    if (req.has_header("Origin")) {
      const std::string origin = lower(trim(req.get_header_value("Origin")));
      const std::string host = lower(trim(req.get_header_value("Host")));
      if (origin != "http://" + host && origin != "https://" + host)
        return refused(403, "cross-origin " + req.method + " refused (Origin '" +
                                req.get_header_value("Origin") + "')");
    }
    if (req.has_header("Sec-Fetch-Site")) {
      const std::string site = lower(trim(req.get_header_value("Sec-Fetch-Site")));
      if (site != "same-origin" && site != "none")
        return refused(403,
                       "cross-site " + req.method + " refused (Sec-Fetch-Site '" + site + "')");
    }
  }
  return {};
}

const httplib::Headers& security_headers() {
  // data: images are the frames and reconstructions the API sends as data URLs.
  static const httplib::Headers headers = {
      {"Content-Security-Policy",
       "default-src 'self'; script-src 'self'; style-src 'self'; img-src 'self' data:; "
       "connect-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; "
       "frame-ancestors 'none'"},
      {"X-Content-Type-Options", "nosniff"},
      {"X-Frame-Options", "DENY"},
      {"Referrer-Policy", "no-referrer"},
      {"Cross-Origin-Opener-Policy", "same-origin"},
      {"Cross-Origin-Resource-Policy", "same-origin"},
  };
  return headers;
}

bool is_loopback_host(const std::string& host) {
  const std::string h = lower(host);
  if (h == "localhost" || (h.size() > 10 && h.ends_with(".localhost"))) return true;
  in_addr v4{};
  if (inet_pton(AF_INET, h.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (inet_pton(AF_INET6, h.c_str(), &v6) == 1) return IN6_IS_ADDR_LOOPBACK(&v6);
  return false;
}

std::string generate_token() {
  unsigned char bytes[24];
  size_t got = 0;
  while (got < sizeof bytes) {
    const ssize_t n = getrandom(bytes + got, sizeof bytes - got, 0);
    if (n <= 0) throw std::runtime_error("cannot read random bytes for the token");
    got += size_t(n);
  }
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned char b : bytes) {
    out += hex[b >> 4];
    out += hex[b & 15];
  }
  return out;
}

bool constant_time_equal(const std::string& a, const std::string& b) {
  // The length is no secret (generated tokens all have 48 digits); the contents are.
  if (a.size() != b.size() || b.empty()) return false;
  unsigned char diff = 0;
  for (size_t i = 0; i < a.size(); ++i) diff |= static_cast<unsigned char>(a[i] ^ b[i]);
  return diff == 0;
}

}  // namespace gwrl::server
