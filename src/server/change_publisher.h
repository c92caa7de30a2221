// Dashboard events from the run store: a thread that wakes whenever the store's version
// moves and publishes what changed since its last look (api_backend.h: "experiment" when
// an experiment's status or progress moved, "stage", "artifact" once a stage is done,
// "metric" while one runs, "removed").
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "experiment/service.h"

namespace gwrl::server {

class ChangePublisher {
 public:
  // `view(record)`: the experiment as the API shows it (carried by "experiment" events).
  using View = std::function<nlohmann::json(const store::ExperimentRecord& experiment)>;
  using Publish = std::function<void(const std::string& type, const nlohmann::json& data)>;
  ChangePublisher(experiment::ExperimentService& service, View view, Publish publish);
  ~ChangePublisher();  // stops and joins the thread
  ChangePublisher(const ChangePublisher&) = delete;
  ChangePublisher& operator=(const ChangePublisher&) = delete;

 private:
  void watch();
  void publish_changes();

  experiment::ExperimentService& service_;
  View view_;
  Publish publish_;
  std::map<int64_t, std::string> seen_experiments_;  // id -> status|progress
  std::map<int64_t, std::string> seen_stages_;       // stage id -> status|progress
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace gwrl::server
