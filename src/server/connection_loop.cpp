// epoll loop: whole-request reads with deadlines, SSE fan-out with bounded backlogs.
#include "server/connection_loop.h"

#include <fcntl.h>
#include <sys/epoll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "server/access_policy.h"
#include "server/event_hub.h"

namespace gwrl::server {

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// Request line and header fields of `head` (up to and without the blank line).
bool parse_head(const std::string& head, httplib::Request& req) {
  size_t line_end = head.find("\r\n");
  const std::string line = head.substr(0, line_end);
  const size_t sp1 = line.find(' ');
  const size_t sp2 = line.find(' ', sp1 == std::string::npos ? sp1 : sp1 + 1);
  if (sp1 == std::string::npos || sp2 == std::string::npos) return false;
  req.method = line.substr(0, sp1);
  req.target = line.substr(sp1 + 1, sp2 - sp1 - 1);
  req.version = line.substr(sp2 + 1);
  if (req.version.rfind("HTTP/1.", 0) != 0 || req.target.empty()) return false;
  req.path = httplib::detail::decode_url(req.target.substr(0, req.target.find('?')), false);
  size_t pos = line_end == std::string::npos ? head.size() : line_end + 2;
  while (pos < head.size()) {
    const size_t end = std::min(head.find("\r\n", pos), head.size());
    const std::string field = head.substr(pos, end - pos);
    const size_t colon = field.find(':');
    if (colon == std::string::npos || colon == 0) return false;
    req.headers.emplace(field.substr(0, colon), trim(field.substr(colon + 1)));
    pos = end + 2;
  }
  return true;
}

std::string chunk(const std::string& data) {
  char size[32];
  std::snprintf(size, sizeof size, "%zx\r\n", data.size());
  return size + data + "\r\n";
}

std::string json_error(int status, const std::string& message) {
  std::string escaped;
  for (char c : message) {
    if (c == '"' || c == '\\') escaped += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) escaped += c;
  }
  return "{\"error\":\"" + escaped + "\",\"status\":" + std::to_string(status) + "}";
}

// What the loop waits for on a connection: its bytes or its hang-up, and room to write
// while a response is still going out.
epoll_event watched_event(int fd, bool sending) {
  epoll_event ev{};
  ev.events = EPOLLIN | EPOLLRDHUP | (sending ? uint32_t(EPOLLOUT) : 0u);
  ev.data.fd = fd;
  return ev;
}

}  // namespace

std::string status_text(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 302:
      return "Found";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 408:
      return "Request Timeout";
    case 411:
      return "Length Required";
    case 413:
      return "Payload Too Large";
    case 431:
      return "Request Header Fields Too Large";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}

std::string simple_response(int status, const std::string& content_type, const std::string& body,
                            const httplib::Headers& extra) {
  std::string out = "HTTP/1.1 " + std::to_string(status) + " " + status_text(status) + "\r\n";
  for (const auto& [k, v] : security_headers()) out += k + ": " + v + "\r\n";
  for (const auto& [k, v] : extra) out += k + ": " + v + "\r\n";
  out += "Content-Type: " + content_type + "\r\nContent-Length: " + std::to_string(body.size()) +
         "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n" + body;
  return out;
}

RequestFrame frame_request(const std::string& bytes, size_t max_head, size_t max_body) {
  RequestFrame f;
  auto refuse = [&](int status, const std::string& why) {
    f.state = RequestFrame::State::refused;
    f.error = simple_response(status, "application/json", json_error(status, why));
    return f;
  };
  const size_t head_end = bytes.find("\r\n\r\n");
  if (head_end == std::string::npos) {
    if (bytes.size() > max_head) return refuse(431, "request headers too large");
    return f;
  }
  if (head_end > max_head) return refuse(431, "request headers too large");
  if (!parse_head(bytes.substr(0, head_end), f.req)) return refuse(400, "malformed request head");
  // Bodies come with a Content-Length (browsers and httplib always send one). A POST
  // without one is refused rather than read as empty: bytes of a body it did send would
  // otherwise be parsed as the next request on the connection.
  if (f.req.has_header("Transfer-Encoding"))
    return refuse(411, "send the body with a Content-Length (chunked bodies are not read)");
  const bool has_body_method =
      f.req.method == "POST" || f.req.method == "PUT" || f.req.method == "PATCH";
  if (has_body_method && !f.req.has_header("Content-Length"))
    return refuse(411, f.req.method + " needs a Content-Length header (0 for no body)");
  size_t body = 0;
  if (f.req.has_header("Content-Length")) {
    const std::string cl = f.req.get_header_value("Content-Length");
    const bool digits =
        !cl.empty() && cl.size() <= 18 && cl.find_first_not_of("0123456789") == std::string::npos;
    if (!digits || f.req.get_header_value_count("Content-Length") > 1)
      return refuse(400, "bad Content-Length");
    body = size_t(std::stoull(cl));
    if (body > max_body)
      return refuse(413, "request body over " + std::to_string(max_body) + " bytes");
  }
  f.size = head_end + 4 + body;
  if (bytes.size() >= f.size) f.state = RequestFrame::State::complete;
  return f;
}

ConnectionLoop::ConnectionLoop(LoopOptions options, EventHub& hub, IsStream is_stream,
                               OpenStream open, Dispatch dispatch)
    : options_(options),
      hub_(hub),
      is_stream_(std::move(is_stream)),
      open_stream_(std::move(open)),
      dispatch_(std::move(dispatch)) {
  epoll_ = epoll_create1(EPOLL_CLOEXEC);
  wake_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (epoll_ < 0 || wake_ < 0) throw std::runtime_error("cannot create the connection loop");
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.fd = wake_;
  epoll_ctl(epoll_, EPOLL_CTL_ADD, wake_, &ev);
  hub_seen_ = hub_.last_id();
  hub_.set_listener([this] {
    hub_changed_ = true;
    const uint64_t one = 1;
    [[maybe_unused]] auto n = ::write(wake_, &one, sizeof one);
  });
  next_heartbeat_ = Clock::now() + milliseconds(options_.heartbeat_ms);
  thread_ = std::thread([this] { run(); });
}

ConnectionLoop::~ConnectionLoop() {
  stop();
  ::close(wake_);
  ::close(epoll_);
}

void ConnectionLoop::adopt(int fd, std::string pending) {
  // With nothing pending (a new connection, or a keep-alive one between requests) the
  // socket is armed in epoll here and the loop takes it when it next wakes, for its bytes
  // or its tick, instead of being woken for it: one wake-up less per request, which is what
  // preempts a training stage's threads (docs/security.md, "Load"). Pushing and arming under
  // the lock the loop takes its batch with means an event for fd implies its entry is there.
  const bool arm = pending.empty();
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);  // the loop never blocks on fd
  {
    std::lock_guard lock(adopt_mutex_);
    if (!stopping_) {
      if (arm) {
        epoll_event ev = watched_event(fd, false);
        epoll_ctl(epoll_, EPOLL_CTL_ADD, fd, &ev);
      }
      adopted_.push_back({fd, std::move(pending), arm});
      fd = -1;
    }
  }
  if (fd >= 0) {
    ::close(fd);
    return;
  }
  if (arm) return;
  const uint64_t one = 1;
  [[maybe_unused]] auto n = ::write(wake_, &one, sizeof one);
}

void ConnectionLoop::stop() {
  {
    std::lock_guard lock(adopt_mutex_);
    if (stopping_.exchange(true)) {
      if (thread_.joinable() && thread_.get_id() != std::this_thread::get_id()) thread_.join();
      return;
    }
  }
  hub_.set_listener(nullptr);
  const uint64_t one = 1;
  [[maybe_unused]] auto n = ::write(wake_, &one, sizeof one);
  if (thread_.joinable()) thread_.join();
  for (const Adopted& a : adopted_) ::close(a.fd);
  adopted_.clear();
}

void ConnectionLoop::watch(int fd, const Conn& c, bool add) {
  epoll_event ev = watched_event(fd, !c.out.empty());
  epoll_ctl(epoll_, add ? EPOLL_CTL_ADD : EPOLL_CTL_MOD, fd, &ev);
}

void ConnectionLoop::run() {
  epoll_event events[128];
  while (!stopping_) {
    const int n = epoll_wait(epoll_, events, 128, 100);
    take_adopted();  // first: an armed socket's event may be among these
    for (int i = 0; i < n; ++i) {
      const int fd = events[i].data.fd;
      if (fd == wake_) {
        uint64_t count;
        while (::read(wake_, &count, sizeof count) > 0) {
        }
        continue;
      }
      auto it = conns_.find(fd);
      if (it == conns_.end()) continue;
      if (events[i].events & (EPOLLERR | EPOLLHUP)) {
        close_conn(fd);
        continue;
      }
      if (events[i].events & (EPOLLIN | EPOLLRDHUP)) on_readable(fd, it->second);
      it = conns_.find(fd);
      if (it != conns_.end() && (events[i].events & EPOLLOUT)) flush(fd, it->second);
    }
    if (hub_changed_.exchange(false)) fan_out();
    tick();
  }
  // Shutdown: end the streams cleanly, drop everything else.
  for (auto& [fd, c] : conns_) {
    if (c.stream) {
      const std::string end = "0\r\n\r\n";
      [[maybe_unused]] auto n = ::send(fd, end.data(), end.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    ::close(fd);
  }
  conns_.clear();
  streams_ = 0;
}

void ConnectionLoop::take_adopted() {
  std::vector<Adopted> batch;
  {
    std::lock_guard lock(adopt_mutex_);
    batch.swap(adopted_);
  }
  for (Adopted& a : batch) {
    const int fd = a.fd;
    if (conns_.size() >= options_.max_connections) {
      if (a.armed) epoll_ctl(epoll_, EPOLL_CTL_DEL, fd, nullptr);
      const std::string r =
          simple_response(503, "application/json", json_error(503, "too many connections"));
      [[maybe_unused]] auto n = ::send(fd, r.data(), r.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      ::close(fd);
      continue;
    }
    Conn& c = conns_[fd];
    c = Conn{};
    c.in = std::move(a.pending);
    c.deadline = Clock::now() + milliseconds(options_.request_timeout_ms);
    if (a.armed) continue;  // adopt() put it in epoll already; its bytes wake the loop
    watch(fd, c, true);
    if (!c.in.empty()) on_request_bytes(fd, c);  // a pipelined request may be complete
  }
}

void ConnectionLoop::on_readable(int fd, Conn& c) {
  char buf[16384];
  while (true) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n > 0) {
      // Event-stream clients have nothing to say; requests are bounded below.
      if (!c.stream && !c.closing) c.in.append(buf, size_t(n));
      if (c.in.size() > options_.max_head + options_.max_body + 4096) break;
      continue;
    }
    if (n == 0) {  // the client closed its side
      close_conn(fd);
      return;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) break;
    close_conn(fd);
    return;
  }
  if (!c.stream && !c.closing) on_request_bytes(fd, c);
}

void ConnectionLoop::answer_and_close(int fd, Conn& c, std::string response) {
  c.in.clear();
  c.closing = true;
  c.out += response;
  c.deadline = Clock::now() + milliseconds(options_.request_timeout_ms);
  flush(fd, c);
}

void ConnectionLoop::on_request_bytes(int fd, Conn& c) {
  RequestFrame frame = frame_request(c.in, options_.max_head, options_.max_body);
  if (frame.state == RequestFrame::State::incomplete) return;
  if (frame.state == RequestFrame::State::refused) {
    answer_and_close(fd, c, std::move(frame.error));
    return;
  }
  const httplib::Request& req = frame.req;
  const size_t request_size = frame.size;
  if (is_stream_(req)) {
    StreamStart start = open_stream_(req);
    c.in.clear();
    if (!start.stream) {
      answer_and_close(fd, c, std::move(start.response));
      return;
    }
    c.stream = true;
    c.cursor = start.cursor;
    c.out = std::move(start.response);
    c.last_sent = Clock::now();
    ++streams_;
    flush(fd, c);
    return;
  }
  // A worker answers it; the connection leaves the loop until the worker hands it back.
  epoll_ctl(epoll_, EPOLL_CTL_DEL, fd, nullptr);
  std::string bytes = std::move(c.in);
  conns_.erase(fd);
  dispatch_(fd, std::move(bytes), request_size, req);
}

void ConnectionLoop::flush(int fd, Conn& c) {
  while (!c.out.empty()) {
    const ssize_t n = ::send(fd, c.out.data(), c.out.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      c.out.erase(0, size_t(n));
      c.last_sent = Clock::now();
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
    close_conn(fd);
    return;
  }
  if (c.out.empty() && c.closing) {
    if (!c.draining) {
      // Lingering close: a client still sending (a refused 2 MiB body) would get a reset,
      // and lose the answer, if we closed with its bytes unread. Read and drop them a while.
      ::shutdown(fd, SHUT_WR);
      c.draining = true;
      c.deadline = Clock::now() + milliseconds(2000);
      watch(fd, c, false);
    }
    return;
  }
  if (c.out.size() > options_.max_stream_backlog) {  // a reader this slow only loses us memory
    close_conn(fd);
    return;
  }
  watch(fd, c, false);
}

void ConnectionLoop::fan_out() {
  const uint64_t last = hub_.last_id();
  if (last == hub_seen_) return;
  hub_seen_ = last;
  std::vector<int> fds;
  for (auto& [fd, c] : conns_)
    if (c.stream) fds.push_back(fd);
  for (int fd : fds) {
    auto it = conns_.find(fd);
    if (it == conns_.end()) continue;
    Conn& c = it->second;
    std::string out;
    for (const auto& e : hub_.wait_after(c.cursor, 0)) {
      out += EventHub::format(e);
      c.cursor = e.id;
    }
    if (out.empty()) continue;
    c.out += chunk(out);
    flush(fd, c);
  }
}

void ConnectionLoop::tick() {
  const auto now = Clock::now();
  const bool heartbeat = now >= next_heartbeat_;
  if (heartbeat) next_heartbeat_ = now + milliseconds(options_.heartbeat_ms);
  std::vector<int> expired, beat;
  for (auto& [fd, c] : conns_) {
    if (c.stream) {
      if (!c.out.empty() && now - c.last_sent > milliseconds(options_.stream_write_timeout_ms))
        expired.push_back(fd);
      else if (heartbeat)
        beat.push_back(fd);
    } else if (now > c.deadline) {
      expired.push_back(fd);  // a slow or silent client: no answer, the socket is closed
    }
  }
  for (int fd : expired) close_conn(fd);
  for (int fd : beat) {
    Conn& c = conns_[fd];
    c.out += chunk(": keep-alive\n\n");
    flush(fd, c);
  }
}

void ConnectionLoop::close_conn(int fd) {
  auto it = conns_.find(fd);
  if (it == conns_.end()) return;
  if (it->second.stream) --streams_;
  epoll_ctl(epoll_, EPOLL_CTL_DEL, fd, nullptr);
  ::close(fd);
  conns_.erase(it);
}

}  // namespace gwrl::server
