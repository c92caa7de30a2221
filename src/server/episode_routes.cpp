// /api/episodes: start a live episode of a trained policy, step it, change its sensors, or
// stream its frames as server-sent events ("frame" per step, then "end"), paced for watching.
#include <httplib.h>

#include <algorithm>
#include <thread>

#include "server/episode_registry.h"
#include "server/event_hub.h"
#include "server/http_server.h"
#include "server/http_util.h"
#include "server/httpd.h"

namespace gwrl::server {

namespace {
using Req = httplib::Request;
using Res = httplib::Response;

std::string sse(const std::string& type, const json& data) {
  return EventHub::format({0, type, data.dump()}).substr(std::string("id: 0\n").size());
}

// Sleeps `interval_ms` between frames (less once the hub closes: the server is stopping),
// looking every few milliseconds whether the client is still there; false as soon as it
// has gone, so a closed stream takes no further step and frees its place in the stream
// pool at once rather than after two more frames.
bool wait_while_watched(httplib::DataSink& sink, int64_t interval_ms, const EventHub& hub) {
  constexpr int kLookMs = 10;
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(interval_ms);
  while (!hub.closed()) {
    if (!sink.is_writable()) return false;
    const auto left = until - std::chrono::steady_clock::now();
    if (left <= std::chrono::milliseconds(0)) return true;
    std::this_thread::sleep_for(
        std::min<std::chrono::steady_clock::duration>(left, std::chrono::milliseconds(kLookMs)));
  }
  return true;
}

json frame_of(LiveEpisode& e) {
  std::lock_guard lock(e.mutex);
  return e.session->frame();
}
}  // namespace

void HttpServer::add_episode_routes() {
  auto& b = backend_;
  auto* episodes = episodes_.get();
  http_->Post("/api/episodes", guarded([&b, episodes](const Req& req, Res& res) {
                check_query_params(req, {});
                const json body = parse_body_object(req, {"policy", "modality", "seed"});
                if (!body.contains("policy") || !body["policy"].is_string())
                  throw ApiError(400, "'policy' (a policy id string) is required", "policy");
                check_id(body["policy"].get<std::string>(), "policy");
                if (!body.contains("modality") || !body["modality"].is_string())
                  throw ApiError(400, "'modality' (\"v\" or \"attr\") is required", "modality");
                if (body.contains("seed") &&
                    (!body["seed"].is_number_integer() || body["seed"].get<int64_t>() < 0))
                  throw ApiError(400, "'seed' must be a non-negative integer", "seed");
                auto episode = episodes->add(b.start_episode(body));
                json out = {{"id", episode->id}};
                {
                  std::lock_guard lock(episode->mutex);
                  out["info"] = episode->session->info();
                  out["frame"] = episode->session->frame();
                }
                send_json(res, out, 201);
              }));
  http_->Get(R"(/api/episodes/([^/]+))", guarded([episodes](const Req& req, Res& res) {
               check_query_params(req, {});
               auto e = episodes->get(req.matches[1]);
               std::lock_guard lock(e->mutex);
               send_json(
                   res,
                   {{"id", e->id}, {"info", e->session->info()}, {"frame", e->session->frame()}});
             }));
  http_->Post(R"(/api/episodes/([^/]+)/step)", guarded([episodes](const Req& req, Res& res) {
                check_query_params(req, {});
                if (!req.body.empty()) parse_body_object(req, {});
                auto e = episodes->get(req.matches[1]);
                std::lock_guard lock(e->mutex);
                if (e->session->done()) throw ApiError(409, "the episode is over", "episode");
                send_json(res, {{"id", e->id}, {"frame", e->session->step()}});
              }));
  // The sensor controls: cut the camera or the attributes, add noise, restore.
  http_->Post(R"(/api/episodes/([^/]+)/sensors)", guarded([episodes](const Req& req, Res& res) {
                check_query_params(req, {});
                const json body = parse_body_object(req, {"camera", "attributes", "noise"});
                auto e = episodes->get(req.matches[1]);
                std::lock_guard lock(e->mutex);
                send_json(res, {{"id", e->id}, {"frame", e->session->set_sensors(body)}});
              }));
  http_->Delete(R"(/api/episodes/([^/]+))", guarded([episodes](const Req& req, Res& res) {
                  check_query_params(req, {});
                  const std::string id = req.matches[1];
                  episodes->remove(id);
                  send_json(res, {{"removed", id}});
                }));
  // Streams from the current step on: the current frame first, then one step every
  // interval_ms until the episode ends. Closing the stream pauses the episode: no step is
  // taken once the client has gone (wait_while_watched).
  http_->Get(R"(/api/episodes/([^/]+)/stream)", guarded([this, episodes](const Req& req, Res& res) {
               check_query_params(req, {"interval_ms"});
               const auto interval = query_int(req, "interval_ms", 150, 0, 5000);
               auto episode = episodes->get(req.matches[1]);
               // Each episode stream steps on a thread of the stream pool (bind()) for as
               // long as it lasts; one more thread than this answers the refusals.
               const int limit = std::max(1, options_.episode_streams);
               if (episode_streams_.fetch_add(1) >= limit) {
                 --episode_streams_;
                 throw ApiError(503, "too many live episode streams (" + std::to_string(limit) +
                                         "); close one or step the episode instead");
               }
               auto started = std::make_shared<bool>(false);
               auto* hub = events_.get();
               res.set_header("Cache-Control", "no-store");
               res.set_chunked_content_provider(
                   "text/event-stream",
                   [episode, started, interval, hub](size_t, httplib::DataSink& sink) {
                     std::string out;
                     bool finished = false;
                     if (!*started) {
                       *started = true;
                       const json frame = frame_of(*episode);
                       out = "retry: 100000\n" + sse("frame", frame);
                       finished = frame.value("done", false);
                     } else {
                       if (!wait_while_watched(sink, interval, *hub)) return false;
                       if (hub->closed()) {
                         sink.done();
                         return true;
                       }
                       std::lock_guard lock(episode->mutex);
                       // Asked again under the lock: a client that closed the stream and
                       // then changes the sensors finds the episode where it left it.
                       if (!sink.is_writable()) return false;
                       if (!episode->session->done()) out = sse("frame", episode->session->step());
                       finished = episode->session->done();
                     }
                     if (finished) out += sse("end", {{"id", episode->id}});
                     if (!sink.write(out.data(), out.size())) return false;
                     if (finished) sink.done();
                     return true;
                   },
                   [this](bool) { --episode_streams_; });
             }));
}

}  // namespace gwrl::server
