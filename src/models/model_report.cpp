// The evaluation file and pictures of a trained model (see model_report.h).
#include "models/model_report.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "models/latent_probe.h"
#include "models/model_config.h"
#include "models/pictures.h"
#include "util/image.h"

namespace gwrl::models {
namespace {

std::vector<int64_t> first(const std::vector<int64_t>& items, size_t n) {
  return {items.begin(), items.begin() + std::min(n, items.size())};
}

// The items a translation is scored on: those whose object shows, or all of them when none
// does (then the scores say what a translation of such views gives).
std::vector<int64_t> scored_items(const envs::Dataset& data, const std::vector<int64_t>& items) {
  std::vector<int64_t> shown = visible_items(data, items);
  return shown.empty() ? items : shown;
}

Metrics with_items_left_out(Metrics m, size_t left_out) {
  m.emplace_back("eval_items/not_visible", double(left_out));
  return m;
}

Metrics write_eval(const Metrics& m, const std::string& dir) {
  write_json_file(dir + "/eval.json", metrics_json(m));
  return m;
}

}  // namespace

Metrics write_vae_report(const VaeModel& vae, const envs::Dataset& data,
                         const std::vector<int64_t>& items, const std::string& dir,
                         const nn::Tensor* latents) {
  Metrics m = evaluate_vae(vae, data, items);
  const Metrics probe = probe_vae(vae, data, items, latents);
  m.insert(m.end(), probe.begin(), probe.end());
  write_eval(m, dir);
  const int scale = picture_scale(data.image_size());
  const std::vector<float> offsets = default_traversal_offsets();
  write_png(dir + "/traversal.png", vae_traversal(vae, data.image(items[0]), offsets, scale));
  write_png(dir + "/reconstructions.png",
            reconstruction_grid(vae, data, first(items, 32), 8, scale));
  return m;
}

Metrics write_gw_report(const GwModel& gw, const VaeModel& vae, const nn::Tensor& latents,
                        const envs::Dataset& data, const std::vector<int64_t>& items,
                        const std::string& dir) {
  const std::vector<int64_t> shown = scored_items(data, items);
  const Metrics m = write_eval(
      with_items_left_out(evaluate_gw(gw, vae, latents, data, shown), items.size() - shown.size()),
      dir);
  write_png(dir + "/translations.png",
            gw_translation_picture(gw, vae, latents, data, first(shown, 8),
                                   picture_scale(data.image_size())));
  return m;
}

Metrics write_avae_report(const AvaeModel& avae, const envs::Dataset& data,
                          const std::vector<int64_t>& items, const std::string& dir) {
  const std::vector<int64_t> shown = scored_items(data, items);
  const Metrics m = write_eval(
      with_items_left_out(evaluate_avae(avae, data, shown), items.size() - shown.size()), dir);
  write_png(dir + "/translations.png", avae_translation_picture(avae, data, first(shown, 8),
                                                                picture_scale(data.image_size())));
  return m;
}

}  // namespace gwrl::models
