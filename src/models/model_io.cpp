// Model files and training checkpoints over nn/checkpoint.h.
#include "models/model_io.h"

#include <stdexcept>

#include "nn/checkpoint.h"

namespace gwrl::models {

namespace {

nlohmann::json parse_metadata(const std::string& path, const std::string& text,
                              const std::string& kind) {
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error&) {
    throw std::runtime_error(path + ": metadata is not JSON");
  }
  const std::string found = meta.is_object() && meta.contains("kind") && meta["kind"].is_string()
                                ? meta["kind"].get<std::string>()
                                : "";
  if (found != kind)
    throw std::runtime_error(path + " holds a '" + (found.empty() ? "?" : found) +
                             "' model, expected '" + kind + "'");
  if (!meta.contains("config")) throw std::runtime_error(path + ": metadata lacks 'config'");
  return meta;
}

}  // namespace

void save_model_file(const std::string& path, const std::string& kind, const nlohmann::json& config,
                     nn::Module& module) {
  const nlohmann::json meta = {{"kind", kind}, {"config", config}};
  nn::save_module(path, module, nullptr, meta.dump());
}

nlohmann::json read_model_config(const std::string& path, const std::string& kind) {
  const nn::Checkpoint ckpt = nn::load_checkpoint(path);
  return parse_metadata(path, ckpt.metadata, kind).at("config");
}

void load_model_params(const std::string& path, nn::Module& module) {
  nn::load_module(path, module, nullptr);
}

void save_training_checkpoint(const std::string& path, const std::string& kind,
                              const nlohmann::json& config, nn::Module& module,
                              nn::Optimizer& optimiser, int64_t next_step) {
  const nlohmann::json meta = {{"kind", kind}, {"config", config}, {"next_step", next_step}};
  nn::save_module(path, module, &optimiser, meta.dump());
}

namespace {

// The config with its step budget removed, wherever the trainer keeps it.
nlohmann::json without_steps(nlohmann::json c) {
  if (c.is_object()) {
    c.erase("steps");
    if (c.contains("config") && c["config"].is_object()) c["config"].erase("steps");
  }
  return c;
}

}  // namespace

int64_t load_training_checkpoint(const std::string& path, const std::string& kind,
                                 const nlohmann::json& config,
                                 const StoredConfigReader& read_config, nn::Module& module,
                                 nn::Optimizer& optimiser, bool steps_may_grow) {
  const nn::Checkpoint ckpt = nn::load_checkpoint(path);
  nlohmann::json meta = parse_metadata(path, ckpt.metadata, kind);
  try {
    meta["config"] = read_config(meta["config"]);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": its config cannot be read: " + e.what());
  }
  const bool only_steps_differ = without_steps(meta["config"]) == without_steps(config);
  if (meta["config"] != config && !(steps_may_grow && only_steps_differ))
    throw std::runtime_error(
        path + " was written with another config; refusing to resume (" + meta["config"].dump() +
        " vs " + config.dump() + ")" +
        (only_steps_differ
             ? "; this run cannot be extended (its schedule depends on the step budget)"
             : ""));
  if (!meta.contains("next_step") || !meta["next_step"].is_number_integer())
    throw std::runtime_error(path + " is a model file, not a training checkpoint");
  const int64_t next = meta["next_step"].get<int64_t>();
  const nlohmann::json& c = config.contains("config") ? config["config"] : config;
  if (c.contains("steps") && c["steps"].is_number_integer() && c["steps"].get<int64_t>() < next)
    throw std::runtime_error(path + " is already at step " + std::to_string(next) + ", past the " +
                             c["steps"].dump() + " steps asked for");
  nn::restore_checkpoint(ckpt, path, module, &optimiser);
  return next;
}

uint64_t module_fingerprint(nn::Module& module) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (auto& [name, p] : module.named_parameters()) {
    const nn::Tensor& t = p->value();
    h = nn::fnv1a64(t.data(), sizeof(float) * size_t(t.numel()), h);
  }
  for (auto& [name, b] : module.named_buffers())
    h = nn::fnv1a64(b->data(), sizeof(float) * size_t(b->numel()), h);
  return h;
}

}  // namespace gwrl::models
