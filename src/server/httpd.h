// httplib::Server split in two: its accept loop hands each socket to the connection loop
// instead of a thread, and answer() runs httplib's request processing on one request the
// loop has read whole. Routes, handlers and error pages stay plain httplib.
#pragma once

#include <httplib.h>

#include <functional>
#include <string>

namespace gwrl::server {

class Httpd final : public httplib::Server {
 public:
  explicit Httpd(std::function<void(int fd)> on_accept);

  // Answers the request in bytes[0, request_size) on fd. Returns whether the connection
  // may carry another request; `rest` then holds the bytes of it already received.
  bool answer(int fd, std::string bytes, size_t request_size, std::string& rest,
              int read_timeout_ms, int write_timeout_ms);
  // Lengthens the listening socket's accept queue (httplib asks for 5), so a burst of
  // connections waits in the kernel instead of retrying SYNs for seconds. After bind.
  void set_backlog(int connections);

 private:
  // Called by httplib's accept loop for each new connection.
  bool process_and_close_socket(socket_t sock) override;

  std::function<void(int fd)> on_accept_;
};

}  // namespace gwrl::server
