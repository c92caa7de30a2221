// Representation names and the encoders behind them: identity for attr, the VAE posterior
// mean for v, the GW encoders (on the VAE mean for v) for gw / gw_nocycle / clip, and the
// AVAE posterior means for avae. Encoding runs in batches through the models' inference
// calls (no graph, batch-norm running statistics).
#include "rl/observation.h"

#include <cstring>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "models/avae.h"
#include "models/gw.h"
#include "models/image_batch.h"
#include "models/model_config.h"
#include "models/vae.h"

namespace gwrl::rl {
namespace {

const std::vector<std::string>& multimodal_models() {
  static const std::vector<std::string> m{"gw", "gw_nocycle", "clip", "avae"};
  return m;
}

// A model file, or the default file inside a model directory.
std::string model_file(const std::string& path, const char* default_name, const std::string& what) {
  if (path.empty()) throw std::runtime_error(what + " needed: pass its file or directory");
  const std::filesystem::path p(path);
  const std::string file = std::filesystem::is_directory(p) ? (p / default_name).string() : path;
  if (!std::filesystem::exists(file)) throw std::runtime_error(what + " not found: " + file);
  return file;
}

void check_env(models::EnvKind kind, const envs::Env& env, const std::string& what) {
  if (models::env_name(kind) != env.name())
    throw std::runtime_error(what + " was trained for '" + models::env_name(kind) +
                             "', the environment is '" + env.name() + "'");
}

nn::Tensor attr_tensor(const envs::Observation* const* obs, int n, int dim) {
  nn::Tensor t({n, dim});
  for (int i = 0; i < n; ++i) {
    if (static_cast<int>(obs[i]->attr.size()) != dim)
      throw std::runtime_error("observation has " + std::to_string(obs[i]->attr.size()) +
                               " attributes, expected " + std::to_string(dim));
    std::memcpy(t.data() + static_cast<size_t>(i) * dim, obs[i]->attr.data(), sizeof(float) * dim);
  }
  return t;
}

nn::Tensor image_tensor(const envs::Observation* const* obs, int n, int size) {
  std::vector<const uint8_t*> ptrs(n);
  const size_t bytes = static_cast<size_t>(size) * size * 3;
  for (int i = 0; i < n; ++i) {
    if (obs[i]->image.size() != bytes)
      throw std::runtime_error("observation image is missing or not " + std::to_string(size) + "x" +
                               std::to_string(size) + " RGB (is rendering on?)");
    ptrs[i] = obs[i]->image.data();
  }
  return models::images_to_tensor(ptrs, size);
}

void copy_out(const nn::Tensor& t, int n, int dim, float* out) {
  if (t.numel() != static_cast<int64_t>(n) * dim)
    throw std::logic_error("encoder produced " + t.shape_string());
  std::memcpy(out, t.data(), sizeof(float) * n * dim);
}

class AttrEncoder final : public ObservationEncoder {
 public:
  explicit AttrEncoder(int dim) : spec_(parse_repr("attr")), dim_(dim) {}
  const ReprSpec& spec() const override { return spec_; }
  int dim() const override { return dim_; }
  void encode(const envs::Observation* const* obs, int n, float* out) override {
    for (int i = 0; i < n; ++i) {
      if (static_cast<int>(obs[i]->attr.size()) != dim_)
        throw std::runtime_error("attr encoder: observation has " +
                                 std::to_string(obs[i]->attr.size()) + " attributes, expected " +
                                 std::to_string(dim_));
      std::memcpy(out + static_cast<size_t>(i) * dim_, obs[i]->attr.data(), sizeof(float) * dim_);
    }
  }

 private:
  ReprSpec spec_;
  int dim_;
};

}  // namespace

struct LoadedModels {
  std::string model;  // the representation's model: "vae", gw, gw_nocycle, clip or avae
  ModelPaths paths;   // the files read (recorded in policy checkpoints)
  std::optional<models::VaeModel> vae;
  std::optional<models::GwModel> gw;
  std::optional<models::AvaeModel> avae;
};

namespace {

// v, gw*_attr, gw*_v, clip_*: a VAE and optionally a GW on top.
class VaeGwEncoder final : public ObservationEncoder {
 public:
  VaeGwEncoder(ReprSpec spec, std::shared_ptr<const LoadedModels> models)
      : spec_(std::move(spec)),
        models_(std::move(models)),
        vae_(*models_->vae),
        gw_(models_->gw ? &*models_->gw : nullptr) {
    image_size_ = vae_.image_size();
    dim_ = gw_ ? gw_->gw_dim() : vae_.latent_dim();
  }
  const ReprSpec& spec() const override { return spec_; }
  int dim() const override { return dim_; }
  ModelPaths model_paths() const override {
    return {models_->paths.vae, models_->paths.model, false};
  }
  const LoadedModels* models() const override { return models_.get(); }
  bool translates() const override { return gw_ != nullptr; }
  nn::Tensor image_from_attr(const nn::Tensor& attr) const override {
    if (!gw_) return ObservationEncoder::image_from_attr(attr);
    return vae_.decode(gw_->translate(models::Modality::kAttr, models::Modality::kV, attr));
  }
  nn::Tensor attr_from_image(const nn::Tensor& images) const override {
    if (!gw_) return ObservationEncoder::attr_from_image(images);
    return gw_->translate(models::Modality::kV, models::Modality::kAttr, vae_.encode_mean(images));
  }
  void encode(const envs::Observation* const* obs, int n, float* out) override {
    if (n == 0) return;
    nn::Tensor z;
    if (spec_.modality == "v") {
      z = vae_.encode_mean(image_tensor(obs, n, image_size_));
      if (gw_) z = gw_->encode(models::Modality::kV, z);
    } else {
      z = gw_->encode(models::Modality::kAttr, attr_tensor(obs, n, gw_->attr_dim()));
    }
    copy_out(z, n, dim_, out);
  }

 private:
  ReprSpec spec_;
  std::shared_ptr<const LoadedModels> models_;
  const models::VaeModel& vae_;
  const models::GwModel* gw_;
  int image_size_ = 0, dim_ = 0;
};

class AvaeEncoder final : public ObservationEncoder {
 public:
  AvaeEncoder(ReprSpec spec, std::shared_ptr<const LoadedModels> models)
      : spec_(std::move(spec)), models_(std::move(models)), avae_(*models_->avae) {}
  const ReprSpec& spec() const override { return spec_; }
  int dim() const override { return avae_.latent_dim(); }
  ModelPaths model_paths() const override { return {"", models_->paths.model, false}; }
  const LoadedModels* models() const override { return models_.get(); }
  bool translates() const override { return true; }
  nn::Tensor image_from_attr(const nn::Tensor& attr) const override {
    return avae_.decode(models::Modality::kV, avae_.encode_mean(models::Modality::kAttr, attr));
  }
  nn::Tensor attr_from_image(const nn::Tensor& images) const override {
    return avae_.decode(models::Modality::kAttr, avae_.encode_mean(models::Modality::kV, images));
  }
  void encode(const envs::Observation* const* obs, int n, float* out) override {
    if (n == 0) return;
    const nn::Tensor z =
        spec_.modality == "v"
            ? avae_.encode_mean(models::Modality::kV, image_tensor(obs, n, avae_.image_size()))
            : avae_.encode_mean(models::Modality::kAttr,
                                attr_tensor(obs, n, avae_.attr_layout().dim()));
    copy_out(z, n, dim(), out);
  }

 private:
  ReprSpec spec_;
  std::shared_ptr<const LoadedModels> models_;
  const models::AvaeModel& avae_;
};

// The image VAE of v, gw*, clip: `paths.vae`, or the untrained `cpu` preset.
void load_vae(LoadedModels& m, const envs::Env& env, const ModelPaths& paths) {
  if (paths.vae.empty() && paths.allow_untrained) {
    m.vae.emplace(models::vae_preset(env.name(), "cpu"));
    return;
  }
  m.paths.vae = model_file(paths.vae, "vae.gwck", "the image VAE (--vae)");
  m.vae.emplace(models::VaeModel::load(m.paths.vae));
  check_env(m.vae->env(), env, "the VAE " + m.paths.vae);
}

// The GW of gw, gw_nocycle, clip on the VAE's latents, checked against `spec`.
void load_gw(LoadedModels& m, const ReprSpec& spec, const envs::Env& env, const ModelPaths& paths) {
  const models::GwVariant variant = models::gw_variant(spec.model);
  if (paths.model.empty() && paths.allow_untrained) {
    m.gw.emplace(models::gw_preset(env.name(), "cpu", variant, models::Regime::kFull),
                 m.vae->latent_dim());
    return;
  }
  m.paths.model = model_file(paths.model, "gw.gwck", "the " + spec.model + " model (--model)");
  m.gw.emplace(models::GwModel::load(m.paths.model));
  if (m.gw->config().variant != variant)
    throw std::runtime_error(
        "the model " + m.paths.model + " is a '" + models::gw_variant_name(m.gw->config().variant) +
        "' model, the observation '" + spec.name + "' needs '" + spec.model + "'");
  if (m.gw->config().env != env.name())
    throw std::runtime_error("the model " + m.paths.model + " was trained for '" +
                             m.gw->config().env + "', the environment is '" + env.name() + "'");
  if (m.gw->v_dim() != m.vae->latent_dim())
    throw std::runtime_error("the model " + m.paths.model + " expects " +
                             std::to_string(m.gw->v_dim()) + "-d VAE latents, the VAE gives " +
                             std::to_string(m.vae->latent_dim()));
}

void load_avae(LoadedModels& m, const envs::Env& env, const ModelPaths& paths) {
  if (paths.model.empty() && paths.allow_untrained) {
    m.avae.emplace(models::avae_preset(env.name(), "cpu"));
    return;
  }
  m.paths.model = model_file(paths.model, "avae.gwck", "the AVAE model (--model)");
  m.avae.emplace(models::AvaeModel::load(m.paths.model));
  if (m.avae->config().env != env.name())
    throw std::runtime_error("the AVAE " + m.paths.model + " was trained for '" +
                             m.avae->config().env + "', the environment is '" + env.name() + "'");
}

}  // namespace

nn::Tensor ObservationEncoder::image_from_attr(const nn::Tensor&) const {
  throw std::logic_error("the representation '" + spec().name + "' has no attr -> v translation");
}

nn::Tensor ObservationEncoder::attr_from_image(const nn::Tensor&) const {
  throw std::logic_error("the representation '" + spec().name + "' has no v -> attr translation");
}

ReprSpec parse_repr(const std::string& name) {
  if (name == "attr") return {name, "", "attr"};
  if (name == "v") return {name, "vae", "v"};
  for (const auto& m : multimodal_models()) {
    if (name == m + "_attr") return {name, m, "attr"};
    if (name == m + "_v") return {name, m, "v"};
  }
  std::string known;
  for (const auto& r : repr_names()) known += (known.empty() ? "" : ", ") + r;
  throw std::invalid_argument("unknown observation representation '" + name + "' (known: " + known +
                              ")");
}

std::vector<std::string> repr_names() {
  std::vector<std::string> names{"attr", "v"};
  for (const auto& m : multimodal_models()) {
    names.push_back(m + "_attr");
    names.push_back(m + "_v");
  }
  return names;
}

bool same_representation_space(const ReprSpec& trained, const ReprSpec& evaluated) {
  if (trained.name == evaluated.name) return true;
  return !trained.unimodal() && trained.model == evaluated.model;
}

std::string other_modality(const std::string& modality) {
  if (modality == "attr") return "v";
  if (modality == "v") return "attr";
  throw std::invalid_argument("unknown modality '" + modality + "' (known: attr, v)");
}

std::string acting_repr(const std::string& trained, const std::string& modality) {
  other_modality(modality);  // checks the name
  const ReprSpec spec = parse_repr(trained);
  if (!spec.unimodal()) return spec.model + "_" + modality;
  if (spec.modality != modality)
    throw std::invalid_argument("this policy was trained on the unimodal representation '" +
                                trained + "' and can only act from '" + spec.modality + "'");
  return spec.name;
}

std::shared_ptr<const LoadedModels> load_models(const std::string& repr, const envs::Env& env,
                                                const ModelPaths& paths) {
  const ReprSpec spec = parse_repr(repr);
  if (spec.name == "attr") return nullptr;
  auto m = std::make_shared<LoadedModels>();
  m->model = spec.model;
  m->paths = paths;
  m->paths.allow_untrained = false;
  if (spec.model == "avae") {
    load_avae(*m, env, paths);
  } else {
    load_vae(*m, env, paths);
    if (spec.model != "vae") load_gw(*m, spec, env, paths);
  }
  return m;
}

std::unique_ptr<ObservationEncoder> make_observation_encoder_on(
    const std::string& repr, const envs::Env& env, std::shared_ptr<const LoadedModels> models) {
  const ReprSpec spec = parse_repr(repr);
  if (spec.name == "attr") return std::make_unique<AttrEncoder>(env.attr_dim());
  if (!models || models->model != spec.model)
    throw std::invalid_argument("the observation '" + spec.name + "' needs the " + spec.model +
                                " models, given " +
                                (models ? "the " + models->model + " ones" : "none"));
  if (spec.model == "avae") return std::make_unique<AvaeEncoder>(spec, std::move(models));
  return std::make_unique<VaeGwEncoder>(spec, std::move(models));
}

std::unique_ptr<ObservationEncoder> make_observation_encoder(const std::string& repr,
                                                             const envs::Env& env,
                                                             const ModelPaths& models) {
  return make_observation_encoder_on(repr, env, load_models(repr, env, models));
}

}  // namespace gwrl::rl
