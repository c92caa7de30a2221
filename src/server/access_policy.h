// Who may talk to the server, decided per request before any route runs (docs/security.md):
// the Host header against DNS rebinding, the token when one is set, and, for requests that
// change state, a JSON content type and a same-origin Origin / Sec-Fetch-Site against
// cross-site request forgery. Also the security headers every response carries.
#pragma once

#include <httplib.h>

#include <string>
#include <vector>

namespace gwrl::server {

struct AccessOptions {
  std::string token;                       // empty: no token needed
  std::vector<std::string> allowed_hosts;  // extra Host names; "*" turns the check off
  std::string bound_host;                  // the address the server listens on
  int port = 0;                            // names the cookie, so two servers never share one
};

// What to do with a request: status 0 lets it through to the routes; otherwise the
// request is answered with `status` and `message` (401, 403) and nothing else runs.
// `set_cookie` / `redirect` are set when a page URL carried a valid ?token=.
struct AccessVerdict {
  int status = 0;
  std::string message;
  std::string set_cookie;
  std::string redirect;
};

class AccessPolicy {
 public:
  explicit AccessPolicy(AccessOptions options);

  AccessVerdict check(const httplib::Request& req) const;

  bool requires_token() const { return !options_.token.empty(); }
  std::string cookie_name() const;

  // The checks one by one (tests, and the event-stream path).
  bool host_allowed(const std::string& host_header) const;
  bool token_presented(const httplib::Request& req) const;

 private:
  AccessOptions options_;
};

// Content-Security-Policy and friends, added to every response.
const httplib::Headers& security_headers();

// Whether `host` (no port) is a loopback name or address: localhost, *.localhost, 127/8, ::1.
bool is_loopback_host(const std::string& host);

// 24 random bytes from the kernel, as 48 hex digits.
std::string generate_token();

// Equal strings, in time independent of where they differ.
bool constant_time_equal(const std::string& a, const std::string& b);

}  // namespace gwrl::server
