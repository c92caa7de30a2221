// DEVELOPMENT STAND-IN until the pipeline lands: an in-memory backend with simulated
// progress, so the pages can be built. Replaced by the real adapter.
#include "server/pipeline_backend.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <thread>

#include "server/data_url.h"
#include "util/image.h"
#include "util/rng.h"

namespace gwrl::server {
namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Image blob_image(float x, float y, float hue, int size = 32) {
  Image im(size, size);
  for (int j = 0; j < size; ++j)
    for (int i = 0; i < size; ++i) {
      const float d = std::hypot(i - x, j - y);
      if (d < 5) {
        auto* p = im.pixel(i, j);
        p[0] = uint8_t(127 + 127 * std::cos(hue));
        p[1] = uint8_t(127 + 127 * std::cos(hue + 2));
        p[2] = uint8_t(127 + 127 * std::cos(hue + 4));
      }
    }
  return im;
}

struct Exp {
  json meta;
  json stages = json::array();
  json metrics = json::object();
  bool cancel = false;
};

class DevEpisode : public EpisodeSession {
 public:
  DevEpisode(std::string policy, std::string modality, uint64_t seed)
      : policy_(std::move(policy)), modality_(std::move(modality)), rng_(seed) {
    x_ = float(rng_.randint(7, 24));
    y_ = float(rng_.randint(7, 24));
  }
  json info() const override {
    return {{"policy", policy_}, {"modality", modality_}, {"environment", "simple-shapes"},
            {"max_steps", 100}};
  }
  json frame() const override {
    const float a[2] = {x_ / 16 - 1, y_ / 16 - 1};
    return {{"step", step_}, {"done", done()}, {"reward", reward_}, {"return", ret_},
            {"action", action_}, {"terminated", x_ == 16 && y_ == 16}, {"truncated", step_ >= 100},
            {"modality", modality_},
            {"attributes", {{"names", {"x", "y"}}, {"values", {a[0], a[1]}}}},
            {"image", png_data_url(upscale(blob_image(x_, y_, 1), 4))},
            {"reconstruction",
             {{"from", modality_ == "v" ? "attr" : "v"},
              {"image", png_data_url(upscale(blob_image(x_ + 1, y_, 1.3f), 4))}}}};
  }
  json step() override {
    if (done()) throw ApiError(409, "the episode is over");
    action_ = x_ < 16 ? 1 : x_ > 16 ? 3 : y_ < 16 ? 2 : 4;
    x_ += action_ == 1 ? 1 : action_ == 3 ? -1 : 0;
    y_ += action_ == 2 ? 1 : action_ == 4 ? -1 : 0;
    ++step_;
    reward_ = -std::hypot(x_ - 16, y_ - 16);
    ret_ += reward_;
    return frame();
  }
  bool done() const override { return step_ >= 100 || (x_ == 16 && y_ == 16); }

 private:
  std::string policy_, modality_;
  Rng rng_;
  float x_, y_, reward_ = 0, ret_ = 0;
  int step_ = 0, action_ = 0;
};

class DevBackend : public ApiBackend {
 public:
  DevBackend() : worker_([this] { loop(); }) {}
  ~DevBackend() override {
    stop_ = true;
    worker_.join();
  }

  json options() override {
    json qc = {{"environments", {"simple-shapes"}}, {"regimes", {"full"}}, {"representations", {"unimodal", "gw"}},
               {"algorithms", {"ppo"}}, {"seeds", 2}, {"rl_steps", 20000}, {"vae_steps", 500}, {"gw_steps", 500}};
    return {{"environments", {{{"id", "simple-shapes"}, {"label", "Simple Shapes"}}, {{"id", "factory"}, {"label", "Factory"}}}},
            {"representations", {{{"id", "unimodal"}, {"label", "unimodal"}}, {{"id", "gw"}, {"label", "GW"}},
                                 {{"id", "gw-no-cycles"}, {"label", "GW w/o cycles"}}, {{"id", "clip"}, {"label", "CLIP-like"}},
                                 {{"id", "avae"}, {"label", "AVAE"}}}},
            {"presets", {{{"name", "quick"}, {"description", "minutes"}, {"config", qc}},
                         {{"name", "paper"}, {"description", "days"}, {"config", qc}}}},
            {"choices", {{{"key", "environments"}, {"label", "Environments"}, {"values", {"simple-shapes", "factory"}}},
                         {{"key", "regimes"}, {"label", "Data regimes"}, {"values", {"full", "low"}}},
                         {{"key", "representations"}, {"label", "Representations"}, {"values", {"unimodal", "gw", "gw-no-cycles", "clip", "avae"}}},
                         {{"key", "algorithms"}, {"label", "Algorithms"}, {"values", {"ppo", "a2c"}}}}},
            {"numbers", {{{"key", "seeds"}, {"label", "Policy seeds"}, {"min", 1}, {"max", 10}},
                         {{"key", "vae_steps"}, {"label", "VAE steps"}, {"min", 1}, {"max", 1000000}},
                         {{"key", "gw_steps"}, {"label", "GW steps"}, {"min", 1}, {"max", 1000000}},
                         {{"key", "rl_steps"}, {"label", "RL steps"}, {"min", 1}, {"max", 10000000}}}}};
  }
  json list_experiments() override {
    std::lock_guard l(m_);
    json out = json::array();
    for (auto& [id, e] : exps_) out.push_back(e.meta);
    return out;
  }
  json create_experiment(const json& req) override {
    const json cfg = req.value("config", json::object());
    if (cfg.contains("seeds") && (!cfg["seeds"].is_number_integer() || cfg["seeds"] < 1 || cfg["seeds"] > 10))
      throw ApiError(400, "seeds must be an integer in 1..10", "config.seeds");
    for (auto& [k, v] : cfg.items())
      if (k != "seeds" && k != "environments" && k != "regimes" && k != "representations" &&
          k != "algorithms" && k != "rl_steps" && k != "vae_steps" && k != "gw_steps")
        throw ApiError(400, "unknown config field '" + k + "'", "config." + k);
    std::lock_guard l(m_);
    const std::string id = "e" + std::to_string(next_++);
    Exp e;
    e.meta = {{"id", id}, {"name", req.value("name", id)}, {"preset", req.value("preset", "quick")},
              {"status", "queued"}, {"progress", 0.0}, {"created_at", now_s()},
              {"started_at", nullptr}, {"finished_at", nullptr}, {"config", cfg}};
    const char* names[] = {"dataset", "vae", "gw", "ppo-attr-s0", "ppo-v-s0", "eval"};
    for (int i = 0; i < 6; ++i) {
      json deps = json::array();
      if (i > 0 && i < 3) deps.push_back(names[i - 1]);
      if (i == 3 || i == 4) deps.push_back("gw");
      if (i == 5) deps = {"ppo-attr-s0", "ppo-v-s0"};
      e.stages.push_back({{"id", names[i]}, {"kind", names[i]}, {"label", names[i]},
                          {"status", "pending"}, {"progress", 0.0}, {"deps", deps}});
    }
    exps_[id] = e;
    publish("experiment", exps_[id].meta);
    return exps_[id].meta;
  }
  json get_experiment(const std::string& id) override {
    std::lock_guard l(m_);
    return find(id).meta;
  }
  json cancel_experiment(const std::string& id) override {
    std::lock_guard l(m_);
    auto& e = find(id);
    if (e.meta["status"] == "done") throw ApiError(409, "already done");
    e.meta["status"] = "cancelled";
    publish("experiment", e.meta);
    return e.meta;
  }
  void remove_experiment(const std::string& id) override {
    std::lock_guard l(m_);
    find(id);
    exps_.erase(id);
    publish("removed", {{"id", id}});
  }
  json stages(const std::string& id) override {
    std::lock_guard l(m_);
    return find(id).stages;
  }
  json metrics(const std::string& id, const std::string& stage) override {
    std::lock_guard l(m_);
    auto& e = find(id);
    if (stage.empty()) return e.metrics;
    if (!e.metrics.contains(stage)) return json::object();
    return {{stage, e.metrics[stage]}};
  }
  json artifacts(const std::string& id) override {
    std::lock_guard l(m_);
    auto& e = find(id);
    json out = json::array();
    if (e.meta["progress"].get<double>() > 0.3) {
      out.push_back({{"name", "vae/traversal.png"}, {"stage", "vae"}, {"kind", "traversal"},
                     {"caption", "latent traversals"}});
      out.push_back({{"name", "vae/reconstruction.png"}, {"stage", "vae"}, {"kind", "reconstruction"},
                     {"caption", "top: inputs, bottom: reconstructions"}});
      out.push_back({{"name", "gw/translation.png"}, {"stage", "gw"}, {"kind", "translation"},
                     {"caption", "real | imagined from attributes"}});
    }
    return out;
  }
  Blob artifact(const std::string& id, const std::string& name) override {
    std::lock_guard l(m_);
    find(id);
    std::vector<Image> tiles;
    for (int i = 0; i < 16; ++i) tiles.push_back(blob_image(8 + i, 16, i * 0.3f));
    const auto png = encode_png(upscale(tile_images(tiles, 8), 2));
    if (name.find("png") == std::string::npos) throw ApiError(404, "no artifact '" + name + "'");
    return {std::string(png.begin(), png.end()), "image/png"};
  }
  json results(const std::string& id) override {
    std::lock_guard l(m_);
    auto& e = find(id);
    json rows = json::array();
    if (e.meta["status"] != "done") return {{"rows", rows}, {"complete", false}};
    Rng r(1);
    for (std::string env : {"simple-shapes", "factory"})
      for (std::string regime : {"full", "low"})
        for (std::string rep : {"unimodal", "gw", "gw-no-cycles", "clip", "avae"})
          for (std::string tr : {"attr", "v"})
            for (std::string te : {"attr", "v"}) {
              if (rep == "unimodal" && tr != te) continue;
              const double m = 1900 * (tr == te ? 1.0 : (rep == "gw" ? 0.95 : 0.2)) - r.uniform() * 400;
              rows.push_back({{"environment", env}, {"regime", regime}, {"representation", rep},
                              {"algorithm", "ppo"}, {"train_modality", tr}, {"test_modality", te},
                              {"setting", rep == "unimodal" ? "unimodal" : tr == te ? "multimodal" : "cross-modal"},
                              {"mean", m}, {"ci_low", m - 150}, {"ci_high", m + 120}, {"seeds", 2}});
            }
    return {{"rows", rows}, {"complete", true}};
  }
  std::string results_csv(const std::string& id) override {
    const json r = results(id);
    std::string out = "environment,regime,representation,algorithm,train_modality,test_modality,setting,mean,ci_low,ci_high,seeds\n";
    for (auto& row : r["rows"])
      out += row["environment"].get<std::string>() + "," + row["regime"].get<std::string>() + "," +
             row["representation"].get<std::string>() + ",ppo," + row["train_modality"].get<std::string>() +
             "," + row["test_modality"].get<std::string>() + "," + row["setting"].get<std::string>() + "," +
             std::to_string(row["mean"].get<double>()) + "," + std::to_string(row["ci_low"].get<double>()) +
             "," + std::to_string(row["ci_high"].get<double>()) + ",2\n";
    return out;
  }
  json policies() override {
    std::lock_guard l(m_);
    json out = json::array();
    for (auto& [id, e] : exps_)
      if (e.meta["status"] == "done")
        for (std::string m : {"attr", "v"})
          out.push_back({{"id", id + "-gw-ppo-" + m + "-s0"}, {"experiment", id}, {"environment", "simple-shapes"},
                         {"representation", "gw"}, {"algorithm", "ppo"}, {"train_modality", m}, {"seed", 0},
                         {"label", "GW / PPO trained on " + m + " (seed 0)"}});
    return out;
  }
  std::unique_ptr<EpisodeSession> start_episode(const json& req) override {
    const std::string p = req["policy"], m = req["modality"];
    if (m != "v" && m != "attr") throw ApiError(400, "modality must be 'v' or 'attr'", "modality");
    bool found = false;
    for (auto& pol : policies()) found |= pol["id"] == p;
    if (!found) throw ApiError(404, "no policy '" + p + "'", "policy");
    return std::make_unique<DevEpisode>(p, m, req.value("seed", 0));
  }
  void set_event_sink(EventSink sink) override {
    std::lock_guard l(m_);
    sink_ = std::move(sink);
  }

 private:
  Exp& find(const std::string& id) {
    auto it = exps_.find(id);
    if (it == exps_.end()) throw ApiError(404, "no experiment '" + id + "'", "experiment");
    return it->second;
  }
  void publish(const std::string& type, const json& data) {
    if (sink_) sink_(type, data);
  }
  void loop() {
    while (!stop_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      std::lock_guard l(m_);
      for (auto& [id, e] : exps_) {
        const std::string s = e.meta["status"];
        if (s == "done" || s == "cancelled") continue;
        if (s == "queued") {
          e.meta["status"] = "running";
          e.meta["started_at"] = now_s();
        }
        double p = e.meta["progress"].get<double>() + 0.02;
        if (p >= 1) {
          p = 1;
          e.meta["status"] = "done";
          e.meta["finished_at"] = now_s();
        }
        e.meta["progress"] = p;
        for (size_t i = 0; i < e.stages.size(); ++i) {
          const double sp = std::clamp(p * 6 - double(i), 0.0, 1.0);
          auto& st = e.stages[i];
          st["progress"] = sp;
          st["status"] = sp >= 1 ? "done" : sp > 0 ? "running" : "pending";
          auto& series = e.metrics[st["id"].get<std::string>()];
          if (sp > 0 && sp < 1) {
            const int step = int(sp * 1000);
            series["loss/total"].push_back({step, 1.0 / (1 + step * 0.01)});
            series["loss/kl"].push_back({step, 0.3 / (1 + step * 0.005)});
            publish("metric", {{"experiment", id}, {"stage", st["id"]}});
          }
        }
        publish("experiment", e.meta);
        publish("stage", {{"experiment", id}});
      }
    }
  }

  std::mutex m_;
  std::map<std::string, Exp> exps_;
  int next_ = 1;
  EventSink sink_;
  std::atomic<bool> stop_{false};
  std::thread worker_;
};

}  // namespace

std::unique_ptr<ApiBackend> make_pipeline_backend(const BackendOptions&) {
  return std::make_unique<DevBackend>();
}

}  // namespace gwrl::server
