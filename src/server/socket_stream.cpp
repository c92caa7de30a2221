// Buffered reads and poll()-bounded writes on a non-blocking socket, for httplib.
#include "server/socket_stream.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace gwrl::server {

namespace {

bool wait_for(int fd, short events, int timeout_ms) {
  pollfd p{fd, events, 0};
  while (true) {
    const int n = ::poll(&p, 1, timeout_ms);
    if (n < 0 && errno == EINTR) continue;
    return n > 0 && (p.revents & (events | POLLHUP | POLLERR));
  }
}

void address_of(const sockaddr_storage& addr, std::string& ip, int& port) {
  char host[NI_MAXHOST] = {0};
  char serv[NI_MAXSERV] = {0};
  if (getnameinfo(reinterpret_cast<const sockaddr*>(&addr), sizeof addr, host, sizeof host, serv,
                  sizeof serv, NI_NUMERICHOST | NI_NUMERICSERV) == 0) {
    ip = host;
    port = std::atoi(serv);
  }
}

}  // namespace

SocketStream::SocketStream(int fd, std::string buffered, int read_timeout_ms, int write_timeout_ms)
    : fd_(fd),
      data_(std::move(buffered)),
      read_timeout_ms_(read_timeout_ms),
      write_timeout_ms_(write_timeout_ms) {}

bool SocketStream::is_readable() const {
  return pos_ < data_.size() || wait_for(fd_, POLLIN, read_timeout_ms_);
}

// A client that closed its end (EOF or an error on the socket) is not written to: the
// first send after its FIN would still succeed, so a streaming route would go on working
// for a reader who left (an episode stream would take steps nobody sees).
bool SocketStream::is_writable() const {
  pollfd p{fd_, POLLIN | POLLRDHUP, 0};
  if (::poll(&p, 1, 0) > 0) {
    if (p.revents & (POLLERR | POLLHUP | POLLRDHUP)) return false;
    char c;
    const ssize_t n = ::recv(fd_, &c, 1, MSG_PEEK | MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR))
      return false;
  }
  return wait_for(fd_, POLLOUT, write_timeout_ms_);
}

ssize_t SocketStream::read(char* ptr, size_t size) {
  if (pos_ == data_.size()) {
    // Only a request httplib finds malformed reads past what the loop delivered.
    if (!wait_for(fd_, POLLIN, read_timeout_ms_)) return -1;
    char buf[4096];
    const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
    if (n <= 0) return n;
    data_.append(buf, size_t(n));
  }
  const size_t n = std::min(size, data_.size() - pos_);
  std::memcpy(ptr, data_.data() + pos_, n);
  pos_ += n;
  return ssize_t(n);
}

ssize_t SocketStream::write(const char* ptr, size_t size) {
  size_t sent = 0;
  while (sent < size) {
    const ssize_t n = ::send(fd_, ptr + sent, size - sent, MSG_NOSIGNAL);
    if (n > 0) {
      sent += size_t(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) &&
        wait_for(fd_, POLLOUT, write_timeout_ms_))
      continue;
    return -1;  // a client that stops reading for the write timeout is dropped
  }
  return ssize_t(sent);
}

void SocketStream::get_remote_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  if (getpeername(fd_, reinterpret_cast<sockaddr*>(&addr), &len) == 0) address_of(addr, ip, port);
}

void SocketStream::get_local_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage addr{};
  socklen_t len = sizeof addr;
  if (getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len) == 0) address_of(addr, ip, port);
}

std::string SocketStream::unread_after(size_t request_size) const {
  const size_t from = std::max(pos_, request_size);
  return from < data_.size() ? data_.substr(from) : std::string();
}

}  // namespace gwrl::server
