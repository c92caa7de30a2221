// An httplib::Stream over a non-blocking socket whose request the connection loop has
// already read: reads are served from those bytes first, so a worker thread never waits
// on a slow client; writes wait at most the write timeout for the socket to drain.
#pragma once

#include <httplib.h>

#include <string>

namespace gwrl::server {

class SocketStream final : public httplib::Stream {
 public:
  SocketStream(int fd, std::string buffered, int read_timeout_ms, int write_timeout_ms);

  bool is_readable() const override;
  // False once the client has closed the connection (httplib's content providers ask).
  bool is_writable() const override;
  ssize_t read(char* ptr, size_t size) override;
  ssize_t write(const char* ptr, size_t size) override;
  void get_remote_ip_and_port(std::string& ip, int& port) const override;
  void get_local_ip_and_port(std::string& ip, int& port) const override;
  socket_t socket() const override { return fd_; }

  // The bytes after the first `request_size` ones that nobody read: a pipelined request.
  std::string unread_after(size_t request_size) const;

 private:
  int fd_;
  std::string data_;  // everything received so far on this connection's current request
  size_t pos_ = 0;    // how much of data_ httplib consumed
  int read_timeout_ms_;
  int write_timeout_ms_;
};

}  // namespace gwrl::server
