// Numeric addresses and localhost resolved without getaddrinfo's name service (see the header).
#include "util/host_address.h"

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>

namespace gwrl {
namespace {

bool is_numeric(const std::string& host) {
  unsigned char buffer[sizeof(struct in6_addr)];
  return inet_pton(AF_INET, host.c_str(), buffer) == 1 ||
         inet_pton(AF_INET6, host.c_str(), buffer) == 1;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool is_localhost(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ends_with(name, ".")) name.pop_back();  // the fully qualified form
  return name == "localhost" || ends_with(name, ".localhost");
}

}  // namespace

std::string numeric_host(const std::string& host) {
  if (is_numeric(host)) return host;
  if (is_localhost(host)) return "127.0.0.1";
  return host;
}

}  // namespace gwrl
