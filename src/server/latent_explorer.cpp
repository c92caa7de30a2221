// Latent traversals on the trained models (see latent_explorer.h). A model's nets switch
// batch-norm modes under const use, so each loaded model decodes under its own lock.
#include "server/latent_explorer.h"

#include <cmath>
#include <optional>

#include "envs/dataset.h"
#include "envs/env.h"
#include "models/avae.h"
#include "models/gw.h"
#include "models/image_batch.h"
#include "models/model_dir.h"
#include "models/pictures.h"
#include "models/vae.h"
#include "server/data_url.h"

namespace gwrl::server {

using models::Modality;

struct LatentExplorer::Loaded {
  std::string id, kind;
  std::mutex mutex;
  std::unique_ptr<envs::Dataset> data;
  std::unique_ptr<envs::Env> env;
  std::optional<models::VaeModel> vae;
  std::optional<models::GwModel> gw;
  std::optional<models::AvaeModel> avae;
};

namespace {

struct Space {
  std::string name, label;
  int dim;
  double min, max;
};

Image to_image(const nn::Tensor& batch) { return models::tensor_to_image(batch, 0); }

nn::Tensor row_tensor(const std::vector<float>& v) {
  nn::Tensor t({1, int64_t(v.size())});
  std::copy(v.begin(), v.end(), t.data());
  return t;
}

std::vector<float> row_values(const nn::Tensor& t) {
  return std::vector<float>(t.data(), t.data() + t.dim(1));
}

const models::AttrLayout& layout_of(const LatentExplorer::Loaded& m) {
  return m.gw ? m.gw->attr_layout() : m.avae->attr_layout();
}

// The spaces a model's sliders move in. VAE and AVAE latents follow N(0, I) a priori
// (+-4 holds nearly all of it); the GW state is a tanh; attributes are [one-hot classes |
// continuous values in [-1, 1]].
std::vector<Space> spaces_of(const LatentExplorer::Loaded& m) {
  if (m.kind == "vae") return {{"vae", "VAE latent", m.vae->latent_dim(), -4, 4}};
  const int attr_dim = layout_of(m).dim();
  if (m.kind == "gw")
    return {{"gw", "GW state", m.gw->gw_dim(), -1, 1},
            {"attr", "attribute vector", attr_dim, -1, 1},
            {"vae", "VAE latent (image domain)", m.gw->v_dim(), -4, 4}};
  return {{"avae", "AVAE latent", m.avae->latent_dim(), -4, 4},
          {"attr", "attribute vector", attr_dim, -1, 1}};
}

// Attributes decoded by a model, as values and as the environment draws them.
json attributes_json(const LatentExplorer::Loaded& m, const std::vector<float>& decoded) {
  const std::vector<float> drawable = models::renderable_attributes(decoded, layout_of(m));
  Image img(m.env->image_size(), m.env->image_size());
  m.env->render_attributes(drawable, img.rgb.data());
  return {{"names", m.env->spec().attr_names}, {"values", decoded}, {"image", png_data_url(img)}};
}

// Checks request["latent"] against the space: its length, finite values, its range.
std::vector<float> latent_of(const json& request, const Space& space) {
  if (!request.contains("latent") || !request["latent"].is_array())
    throw ApiError(400, "'latent' (an array of numbers) is required", "latent");
  const json& a = request["latent"];
  if (int(a.size()) != space.dim)
    throw ApiError(400,
                   "'latent' must hold " + std::to_string(space.dim) + " numbers for space '" +
                       space.name + "', got " + std::to_string(a.size()),
                   "latent");
  std::vector<float> out;
  for (size_t i = 0; i < a.size(); ++i) {
    const std::string field = "latent[" + std::to_string(i) + "]";
    if (!a[i].is_number()) throw ApiError(400, field + " must be a number", field);
    const double v = a[i].get<double>();
    if (!std::isfinite(v) || v < space.min || v > space.max)
      throw ApiError(400,
                     field + " must be a finite number in [" + json(space.min).dump() + ", " +
                         json(space.max).dump() + "]",
                     field);
    out.push_back(float(v));
  }
  return out;
}

}  // namespace

LatentExplorer::~LatentExplorer() = default;

size_t LatentExplorer::cached() const {
  std::lock_guard lock(mutex_);
  return models_.size();
}

std::shared_ptr<LatentExplorer::Loaded> LatentExplorer::load(const ModelStage& stage) {
  {
    std::lock_guard lock(mutex_);
    for (auto it = models_.begin(); it != models_.end(); ++it)
      if ((*it)->id == stage.id) {
        auto found = *it;
        models_.splice(models_.begin(), models_, it);
        return found;
      }
  }
  // Loaded outside the lock: other stages' requests go on meanwhile.
  auto m = std::make_shared<Loaded>();
  m->id = stage.id;
  m->kind = stage.kind;
  try {
    m->data = std::make_unique<envs::Dataset>(stage.dataset_dir.string());
    m->env = envs::make_env(m->data->env_name());
    if (stage.kind == "vae" || stage.kind == "gw")
      m->vae = models::VaeModel::load(
          ((stage.kind == "vae" ? stage.dir : stage.vae_dir) / models::kVaeFile).string());
    if (stage.kind == "gw") m->gw = models::GwModel::load((stage.dir / models::kGwFile).string());
    if (stage.kind == "avae")
      m->avae = models::AvaeModel::load((stage.dir / models::kAvaeFile).string());
  } catch (const ApiError&) {
    throw;
  } catch (const std::exception& e) {
    throw ApiError(500, "cannot load the model of stage " + stage.id + ": " + e.what());
  }
  std::lock_guard lock(mutex_);
  models_.push_front(m);
  while (models_.size() > limit_) models_.pop_back();
  return m;
}

json LatentExplorer::encode_item(const ModelStage& stage, int64_t item) {
  auto m = load(stage);
  std::lock_guard lock(m->mutex);
  const int64_t n = m->data->size();
  if (item < 0 || item >= n)
    throw ApiError(400, "'item' must be in [0, " + std::to_string(n) + ")", "item");
  const int64_t items[] = {item};
  const nn::Tensor image = models::gather_images(*m->data, items);
  const nn::Tensor attrs = models::gather_attrs(*m->data, items);
  json values = json::object();
  if (m->vae) values["vae"] = row_values(m->vae->encode_mean(image));
  if (m->gw) {
    values["attr"] = row_values(attrs);
    // The GW state of the image (the modality a visual policy acts from).
    values["gw"] = row_values(
        m->gw->encode(Modality::kV, row_tensor(values["vae"].get<std::vector<float>>())));
  }
  if (m->avae) {
    values["attr"] = row_values(attrs);
    values["avae"] = row_values(m->avae->encode_mean(Modality::kV, image));
  }
  json spaces = json::array();
  for (const auto& s : spaces_of(*m)) {
    json j = {{"name", s.name}, {"label", s.label}, {"dim", s.dim},
              {"min", s.min},   {"max", s.max},     {"values", values[s.name]}};
    if (s.name == "attr") j["names"] = m->env->spec().attr_names;
    spaces.push_back(j);
  }
  return {{"stage", stage.id},
          {"kind", stage.kind},
          {"environment", m->data->env_name()},
          {"items", n},
          {"item", item},
          {"image", png_data_url(to_image(image))},
          {"attributes", {{"names", m->env->spec().attr_names}, {"values", row_values(attrs)}}},
          {"spaces", spaces}};
}

json LatentExplorer::decode(const ModelStage& stage, const json& request) {
  auto m = load(stage);
  std::lock_guard lock(m->mutex);
  if (!request.contains("space") || !request["space"].is_string())
    throw ApiError(400, "'space' (a latent space of this model) is required", "space");
  const std::string name = request["space"];
  std::optional<Space> space;
  std::string known;
  for (const auto& s : spaces_of(*m)) {
    known += (known.empty() ? "" : ", ") + s.name;
    if (s.name == name) space = s;
  }
  if (!space)
    throw ApiError(400, "a " + stage.kind + " has no space '" + name + "' (" + known + ")",
                   "space");
  const nn::Tensor z = row_tensor(latent_of(request, *space));
  json out = {{"space", name}};
  if (name == "vae") {
    out["image"] = png_data_url(to_image(m->vae->decode(z)));
    if (m->gw)
      out["attributes"] =
          attributes_json(*m, row_values(m->gw->translate(Modality::kV, Modality::kAttr, z)));
  } else if (name == "gw") {
    out["image"] = png_data_url(to_image(m->vae->decode(m->gw->decode(Modality::kV, z))));
    out["attributes"] = attributes_json(*m, row_values(m->gw->decode(Modality::kAttr, z)));
  } else if (name == "attr" && m->gw) {
    const nn::Tensor v = m->gw->translate(Modality::kAttr, Modality::kV, z);
    out["image"] = png_data_url(to_image(m->vae->decode(v)));
    out["attributes"] = attributes_json(*m, row_values(z));
  } else if (name == "attr") {
    const nn::Tensor latent = m->avae->encode_mean(Modality::kAttr, z);
    out["image"] = png_data_url(to_image(m->avae->decode(Modality::kV, latent)));
    out["attributes"] = attributes_json(*m, row_values(z));
  } else {  // avae
    out["image"] = png_data_url(to_image(m->avae->decode(Modality::kV, z)));
    out["attributes"] = attributes_json(*m, row_values(m->avae->decode(Modality::kAttr, z)));
  }
  return out;
}

}  // namespace gwrl::server
