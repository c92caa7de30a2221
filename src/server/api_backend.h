// What the HTTP server needs from the rest of gwrl, as one abstract class: the
// experiments (create, list, cancel, delete, stages, metrics, evaluations, artifacts,
// results), the
// trained policies and live episodes. pipeline_backend.cpp implements it on the real run
// store and pipeline; the server only speaks JSON, so the wire format is set here.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace gwrl::server {

using json = nlohmann::json;

// A request the backend refuses. status: 400 bad value, 404 unknown id, 409 conflict
// (e.g. deleting a running experiment). `field` is the JSON path of the bad value
// ("config.seeds"), empty when no single field is to blame.
struct ApiError : std::runtime_error {
  ApiError(int status, std::string message, std::string field = "")
      : std::runtime_error(std::move(message)), status(status), field(std::move(field)) {}
  int status;
  std::string field;
};

struct Blob {
  std::string bytes;
  std::string mime;  // "image/png"
};

// One episode a trained policy plays, stepped on demand. Frames are JSON objects:
// {step, done, reward, return, action, attributes: {names, values}, image (data URL),
//  modality, reconstruction: {from, image (data URL)}, terminated, truncated}.
class EpisodeSession {
 public:
  virtual ~EpisodeSession() = default;
  virtual json info() const = 0;   // policy, modality, env, seed, max_steps
  virtual json frame() const = 0;  // the current frame (step 0 right after reset)
  virtual json step() = 0;         // acts once and returns the new frame; throws when done
  virtual bool done() const = 0;
  // The sensor controls: {"camera"?: bool, "attributes"?: bool, "noise"?: number}, from the
  // current frame on; returns the current frame read again through them.
  virtual json set_sensors(const json& request) = 0;
};

// An event for live pages: type "experiment" (status/progress changed), "stage",
// "metric" (new points), "removed"; data carries at least the experiment id.
using EventSink = std::function<void(const std::string& type, const json& data)>;

class ApiBackend {
 public:
  virtual ~ApiBackend() = default;

  // Everything the launch form offers: environments, presets (with their settings),
  // regimes, representations, algorithms, limits.
  virtual json options() = 0;

  virtual json list_experiments() = 0;
  // request: {"name"?, "preset", "config"?: {overrides}}; returns the new experiment.
  virtual json create_experiment(const json& request) = 0;
  // What create_experiment(request) would run, timed from this store's measurements:
  // {"seconds", "unknown_stages", "stages", "timed_stages" (measurements used), "reused"}.
  virtual json estimate(const json& request) = 0;
  virtual json get_experiment(const std::string& id) = 0;
  virtual json cancel_experiment(const std::string& id) = 0;
  virtual void remove_experiment(const std::string& id) = 0;

  virtual json stages(const std::string& id) = 0;
  // {stage: {metric: [[step, value], ...]}} for one stage, or every stage when empty;
  // long series thinned to about 2000 points unless `full`.
  virtual json metrics(const std::string& id, const std::string& stage, bool full) = 0;
  // Every point of those series as CSV: stage, stage_key, metric, step, value.
  virtual std::string metrics_csv(const std::string& id, const std::string& stage) = 0;
  // A finished model stage's held-out evaluation (its eval.json); 404 when it has none.
  virtual json evaluation(const std::string& id, const std::string& stage) = 0;
  virtual json artifacts(const std::string& id) = 0;
  virtual Blob artifact(const std::string& id, const std::string& name) = 0;
  virtual json results(const std::string& id) = 0;
  virtual std::string results_csv(const std::string& id) = 0;
  // The rows behind the aggregates: one per policy seed and test modality.
  virtual json seed_results(const std::string& id) = 0;
  virtual std::string seed_results_csv(const std::string& id) = 0;

  // A finished vae, gw or avae stage's latent spaces: dataset item `item` encoded into
  // each (latent_explorer.h), and any point of one decoded; 404 for another kind of stage.
  virtual json latent_item(const std::string& id, const std::string& stage, int64_t item) = 0;
  virtual json latent_decode(const std::string& id, const std::string& stage,
                             const json& request) = 0;

  virtual json policies() = 0;
  // request: {"policy", "modality", "seed"?}
  virtual std::unique_ptr<EpisodeSession> start_episode(const json& request) = 0;

  // The backend calls `sink` from any thread whenever something changes.
  virtual void set_event_sink(EventSink sink) = 0;
};

}  // namespace gwrl::server
