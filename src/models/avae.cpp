// AVAE baseline: the two VAEs, the joint loss with the symmetric posterior KL, the trainer.
#include "models/avae.h"

#include <stdexcept>

#include "models/gw_losses.h"
#include "models/image_batch.h"
#include "models/model_io.h"
#include "nn/losses.h"
#include "nn/ops.h"

namespace gwrl::models {

namespace {

constexpr uint64_t kInitStream = 0x617661652d696e69ull;   // "avae-ini"
constexpr uint64_t kNoiseStream = 0x617661652d6e6f69ull;  // "avae-noi"
constexpr uint64_t kBatchStream = 0x617661652d626174ull;  // "avae-bat"

}  // namespace

AttrEncoder::AttrEncoder(const AttrLayout& layout_, int hidden, int latent, Rng& rng)
    : layout(layout_) {
  if (layout.classes > 0) in_class = nn::Linear(layout.classes, hidden, true, rng);
  in_continuous = nn::Linear(layout.continuous, hidden, true, rng);
  hidden1 = nn::Linear(hidden, hidden, true, rng);
  to_latent = nn::Linear(hidden, latent, true, rng);
  to_mean = nn::Linear(latent, latent, true, rng);
  to_logvar = nn::Linear(latent, latent, true, rng);
}

void AttrEncoder::children(nn::ChildList& out) {
  if (layout.classes > 0) out.emplace_back("in_class", &in_class);
  out.emplace_back("in_continuous", &in_continuous);
  out.emplace_back("hidden1", &hidden1);
  out.emplace_back("to_latent", &to_latent);
  out.emplace_back("mean", &to_mean);
  out.emplace_back("logvar", &to_logvar);
}

Posterior AttrEncoder::forward(const nn::Var& attrs) const {
  const int64_t d = layout.dim();
  nn::Var h = in_continuous.forward(nn::slice(attrs, 1, layout.classes, d));
  if (layout.classes > 0) h = h + in_class.forward(nn::slice(attrs, 1, 0, layout.classes));
  h = nn::relu(h);
  h = nn::relu(hidden1.forward(h));
  h = nn::relu(to_latent.forward(h));
  return {to_mean.forward(h), to_logvar.forward(h)};
}

AttrDecoder::AttrDecoder(const AttrLayout& layout_, int hidden, int latent, Rng& rng)
    : layout(layout_) {
  hidden0 = nn::Linear(latent, hidden, true, rng);
  hidden1 = nn::Linear(hidden, hidden, true, rng);
  if (layout.classes > 0) out_class = nn::Linear(hidden, layout.classes, true, rng);
  out_continuous = nn::Linear(hidden, layout.continuous, true, rng);
}

void AttrDecoder::children(nn::ChildList& out) {
  out.emplace_back("hidden0", &hidden0);
  out.emplace_back("hidden1", &hidden1);
  if (layout.classes > 0) out.emplace_back("out_class", &out_class);
  out.emplace_back("out_continuous", &out_continuous);
}

void AvaeNet::children(nn::ChildList& out) {
  out.emplace_back("vision_encoder", &image_encoder);
  out.emplace_back("vision_decoder", &image_decoder);
  out.emplace_back("attr_encoder", &attr_encoder);
  out.emplace_back("attr_decoder", &attr_decoder);
}

nn::Var AttrDecoder::forward(const nn::Var& z) const {
  const nn::Var h = nn::relu(hidden1.forward(nn::relu(hidden0.forward(z))));
  const nn::Var cont = nn::tanh(out_continuous.forward(h));
  if (layout.classes == 0) return cont;
  return nn::concat({nn::log_softmax(out_class.forward(h), 1), cont}, 1);
}

AvaeModel::AvaeModel(const AvaeConfig& config, uint64_t init_seed)
    : config_(config), kind_(env_kind(config.env)), layout_(models::attr_layout(kind_)) {
  validate(config_);
  Rng rng(mix_seed(init_seed, kInitStream));
  const int w = config_.width, l = config_.latent_dim, h = config_.attr_hidden;
  net_.image_encoder = ImageEncoder(kind_, w, l, rng);
  net_.image_decoder = ImageDecoder(kind_, w, l, rng);
  net_.attr_encoder = AttrEncoder(layout_, h, l, rng);
  net_.attr_decoder = AttrDecoder(layout_, h, l, rng);
}

Posterior AvaeModel::encode(Modality m, const nn::Var& x) const {
  if (m == Modality::kV) {
    const int s = image_size();
    if (x.rank() != 4 || x.dim(1) != 3 || x.dim(2) != s || x.dim(3) != s)
      throw std::invalid_argument("avae encode(v): expected images [N, 3, " + std::to_string(s) +
                                  ", " + std::to_string(s) + "], got " + x.shape_string());
    return net_.image_encoder.forward(x);
  }
  if (x.rank() != 2 || x.dim(1) != layout_.dim())
    throw std::invalid_argument("avae encode(attr): expected [N, " + std::to_string(layout_.dim()) +
                                "], got " + x.shape_string());
  return net_.attr_encoder.forward(x);
}

nn::Var AvaeModel::decode_raw(Modality m, const nn::Var& z) const {
  if (z.rank() != 2 || z.dim(1) != latent_dim())
    throw std::invalid_argument("avae decode: expected latents [N, " +
                                std::to_string(latent_dim()) + "], got " + z.shape_string());
  return m == Modality::kV ? net_.image_decoder.forward(z) : net_.attr_decoder.forward(z);
}

nn::Tensor AvaeModel::encode_mean(Modality m, const nn::Tensor& x) const {
  nn::NoGradGuard no_grad;
  EvalScope eval(net_);
  return encode(m, nn::Var(x)).mean.value();
}

nn::Tensor AvaeModel::decode(Modality m, const nn::Tensor& z) const {
  nn::NoGradGuard no_grad;
  EvalScope eval(net_);
  const nn::Var raw = decode_raw(m, nn::Var(z));
  if (m == Modality::kV || layout_.classes == 0) return raw.value();
  return nn::concat({nn::exp(nn::slice(raw, 1, 0, layout_.classes)),
                     nn::slice(raw, 1, layout_.classes, layout_.dim())},
                    1)
      .value();
}

void AvaeModel::save(const std::string& path) const {
  save_model_file(path, "avae", to_json(config_), net_);
}

AvaeModel AvaeModel::load(const std::string& path) {
  const AvaeConfig c = avae_config_from_json(read_model_config(path, "avae"), AvaeConfig{});
  AvaeModel m(c);
  load_model_params(path, m.net_);
  m.set_training(false);
  return m;
}

AvaeLosses avae_loss(const AvaeModel& m, const nn::Tensor& images, const nn::Tensor& attrs,
                     Rng& noise) {
  const AvaeConfig& c = m.config();
  const nn::Var x(images), a(attrs);
  const Posterior qv = m.encode(Modality::kV, x);
  const Posterior qa = m.encode(Modality::kAttr, a);
  AvaeLosses l;
  l.recon_v = half_sse_per_item(m.decode_raw(Modality::kV, reparameterise(qv, noise)), x);
  l.recon_attr =
      attr_loss(m.decode_raw(Modality::kAttr, reparameterise(qa, noise)), a, m.attr_layout()) *
      c.attr_recon_weight;
  l.kl_v = nn::mean(nn::gaussian_kl_standard(qv.mean, qv.logvar));
  l.kl_attr = nn::mean(nn::gaussian_kl_standard(qa.mean, qa.logvar));
  l.cross_kl = nn::mean(nn::gaussian_kl(qv.mean, qv.logvar, qa.mean, qa.logvar) +
                        nn::gaussian_kl(qa.mean, qa.logvar, qv.mean, qv.logvar));
  l.total = l.recon_v + l.recon_attr + (l.kl_v + l.kl_attr) * c.beta + l.cross_kl * c.cross_kl;
  return l;
}

AvaeModel train_avae(const envs::Dataset& data, Regime regime, const AvaeConfig& config,
                     const TrainOptions& options) {
  validate(config);
  if (data.env_name() != config.env)
    throw std::invalid_argument("train_avae: dataset is for '" + data.env_name() +
                                "', config for '" + config.env + "'");
  AvaeModel m(config, options.seed);
  if (data.image_size() != m.image_size())
    throw std::invalid_argument("train_avae: dataset images are " +
                                std::to_string(data.image_size()) + " pixels, expected " +
                                std::to_string(m.image_size()));
  const TrainingSets sets = training_sets(data, regime);
  nn::AdamOptions adam;
  adam.lr = config.lr;
  nn::Adam optimiser(m.module().parameters(), adam);
  BatchSampler sampler(sets.paired, config.batch_size, mix_seed(options.seed, kBatchStream));
  const nlohmann::json cfg = {{"config", to_json(config)}, {"regime", regime_name(regime)}};

  TrainLoop loop;
  loop.model = "avae";
  loop.total_steps = config.steps;
  loop.step = [&](int64_t step) -> StepLosses {
    const std::vector<int64_t> idx = sampler.batch(step);
    const nn::Tensor images = gather_images(data, idx), attrs = gather_attrs(data, idx);
    Rng noise(mix_seed(mix_seed(options.seed, kNoiseStream), uint64_t(step)));
    optimiser.zero_grad();
    const AvaeLosses l = avae_loss(m, images, attrs, noise);
    l.total.backward();
    optimiser.step();
    return {{"loss", l.total.item()},
            {"recon_v", l.recon_v.item()},
            {"recon_attr", l.recon_attr.item()},
            {"kl_v", l.kl_v.item()},
            {"kl_attr", l.kl_attr.item()},
            {"cross_kl", l.cross_kl.item()}};
  };
  loop.save = [&](const std::string& path, int64_t next) {
    save_training_checkpoint(path, "avae", cfg, m.module(), optimiser, next);
  };
  loop.load = [&](const std::string& path) {
    const StoredConfigReader read = [](const nlohmann::json& j) {
      nlohmann::json out = j;
      out["config"] = to_json(avae_config_from_json(j.at("config"), AvaeConfig{}));
      return out;
    };
    return load_training_checkpoint(path, "avae", cfg, read, m.module(), optimiser,
                                    /*steps_may_grow=*/true);
  };
  m.set_training(true);
  run_train_loop(loop, options);
  m.set_training(false);
  return m;
}

}  // namespace gwrl::models
