// Live episodes (see live_episode.h). PLACEHOLDER until the rl library's policy loading
// lands on main.
#include "server/live_episode.h"

namespace gwrl::server {

std::unique_ptr<EpisodeSession> make_live_episode(const LiveEpisodeSpec&) {
  throw ApiError(503, "live episodes are not available yet (policy loading is missing)");
}

}  // namespace gwrl::server
