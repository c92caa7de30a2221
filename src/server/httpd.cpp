// The accept loop's "task queue" runs each task inline: the task is only a hand-off.
#include "server/httpd.h"

#include <sys/socket.h>
#include <unistd.h>

#include "server/socket_stream.h"

namespace gwrl::server {

namespace {
class InlineQueue final : public httplib::TaskQueue {
 public:
  void enqueue(std::function<void()> fn) override { fn(); }
  void shutdown() override {}
};
}  // namespace

Httpd::Httpd(std::function<void(int fd)> on_accept) : on_accept_(std::move(on_accept)) {
  new_task_queue = [] { return new InlineQueue(); };
}

bool Httpd::process_and_close_socket(socket_t sock) {
  on_accept_(sock);
  return true;
}

void Httpd::set_backlog(int connections) {
  if (svr_sock_ != INVALID_SOCKET) ::listen(svr_sock_, connections);
}

bool Httpd::answer(int fd, std::string bytes, size_t request_size, std::string& rest,
                   int read_timeout_ms, int write_timeout_ms) {
  SocketStream stream(fd, std::move(bytes), read_timeout_ms, write_timeout_ms);
  bool connection_closed = false;
  const bool ok = process_request(stream, false, connection_closed, nullptr);
  rest = stream.unread_after(request_size);
  return ok && !connection_closed;
}

}  // namespace gwrl::server
