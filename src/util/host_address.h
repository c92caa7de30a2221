// Host names for listening sockets without a name service. A static glibc looks names up
// only through NSS modules it loads at run time, which an empty root or a FROM scratch
// image lacks; numeric addresses and localhost (RFC 6761) need no look-up at all.
#pragma once

#include <string>

namespace gwrl {

// `host` as a numeric address: itself when it is a numeric IPv4 or IPv6 address,
// 127.0.0.1 for localhost and names under .localhost, any other name unchanged (for the
// system's resolver, which a static gwrl can use only where glibc's NSS modules are).
std::string numeric_host(const std::string& host);

}  // namespace gwrl
