// Live episodes (see live_episode.h). Until the models library (VAE, GW, AVAE) is on
// main, starting one is refused with a 503 naming what is missing.
#include "server/live_episode.h"

namespace gwrl::server {

std::unique_ptr<EpisodeSession> make_live_episode(const LiveEpisodeSpec&) {
  throw ApiError(503, "live episodes are not available yet: the models library is not built into this gwrl");
}

}  // namespace gwrl::server
