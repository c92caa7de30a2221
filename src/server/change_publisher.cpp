// Store changes as events (see change_publisher.h).
#include "server/change_publisher.h"

namespace gwrl::server {

using nlohmann::json;

ChangePublisher::ChangePublisher(experiment::ExperimentService& service, View view, Publish publish)
    : service_(service), view_(std::move(view)), publish_(std::move(publish)) {
  thread_ = std::thread([this] { watch(); });
}

ChangePublisher::~ChangePublisher() {
  stop_ = true;
  thread_.join();
}

void ChangePublisher::watch() {
  uint64_t version = 0;
  while (!stop_) {
    const uint64_t now = service_.wait_for_change(version, 300);
    if (now == version) continue;
    version = now;
    try {
      publish_changes();
    } catch (const std::exception&) {
      // A concurrent delete can make a record vanish mid-look; the next change retries.
    }
  }
}

void ChangePublisher::publish_changes() {
  std::map<int64_t, std::string> current;
  for (const auto& e : service_.list()) {
    const json view = view_(e);
    const std::string state =
        e.status + "|" + std::to_string(int(view["progress"].get<double>() * 1000));
    current[e.id] = state;
    const bool changed = seen_experiments_[e.id] != state;
    if (!changed && e.status != "running") continue;
    if (changed) publish_("experiment", view);
    for (const auto& s : service_.stages(e.id)) {
      const std::string st = s.status + "|" + std::to_string(int(s.progress * 1000));
      const std::string sid = std::to_string(s.id), eid = std::to_string(e.id);
      if (seen_stages_[s.id] != st) {
        seen_stages_[s.id] = st;
        publish_(
            "stage",
            {{"experiment", eid}, {"stage", sid}, {"status", s.status}, {"progress", s.progress}});
        if (s.status == "done") publish_("artifact", {{"experiment", eid}, {"stage", sid}});
      }
      if (s.status == "running") publish_("metric", {{"experiment", eid}, {"stage", sid}});
    }
  }
  for (const auto& [id, state] : seen_experiments_)
    if (!current.count(id)) publish_("removed", {{"id", std::to_string(id)}});
  seen_experiments_ = std::move(current);
}

}  // namespace gwrl::server
