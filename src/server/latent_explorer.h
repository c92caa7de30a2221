// Interactive latent traversals for the dashboard: a finished VAE, GW or AVAE stage's model,
// loaded once and kept (a few at a time, least recently used dropped), encodes a dataset
// item into each of its latent spaces and decodes any point of one back to what it means:
// VAE latent -> image; GW state -> image and attributes side by side (through both
// decoders); attribute vector -> the image the GW imagines from it; AVAE latent -> image
// and attributes. Requests are bounded: a latent must have the space's length and finite
// values inside the space's range, else a 400 naming the field.
#pragma once

#include <cstdint>
#include <filesystem>
#include <list>
#include <memory>
#include <mutex>
#include <string>

#include "server/api_backend.h"

namespace gwrl::server {

// Where a model stage's files are: its output, its dataset's and (GW) its VAE's.
struct ModelStage {
  std::string id;    // the stage id (the cache key)
  std::string kind;  // vae | gw | avae
  std::filesystem::path dir, dataset_dir, vae_dir;
};

class LatentExplorer {
 public:
  explicit LatentExplorer(size_t cache_limit = 4) : limit_(cache_limit) {}
  ~LatentExplorer();

  // {stage, kind, environment, items, item, image, attributes: {names, values},
  //  spaces: [{name, label, dim, min, max, names?, values}]}: item `item`'s latent in
  // every space of the model. 400 (field "item") outside [0, items).
  json encode_item(const ModelStage& stage, int64_t item);
  // request {space, latent: [...]} -> {space, image, attributes?: {names, values, image}}.
  json decode(const ModelStage& stage, const json& request);

  size_t cached() const;

  struct Loaded;  // a stage's model, dataset and environment (defined in the .cpp)

 private:
  std::shared_ptr<Loaded> load(const ModelStage& stage);

  size_t limit_;
  mutable std::mutex mutex_;
  std::list<std::shared_ptr<Loaded>> models_;  // most recently used first
};

}  // namespace gwrl::server
