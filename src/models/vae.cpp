// beta-VAE: architectures of docs/design.md section 4, loss, inference helpers, trainer.
#include "models/vae.h"

#include <algorithm>
#include <stdexcept>

#include "models/image_batch.h"
#include "models/model_io.h"
#include "nn/losses.h"
#include "nn/ops.h"

namespace gwrl::models {

namespace {

constexpr uint64_t kInitStream = 0x7661652d696e6974ull;   // "vae-init"
constexpr uint64_t kNoiseStream = 0x7661652d6e6f6973ull;  // "vae-nois"
constexpr uint64_t kBatchStream = 0x7661652d62617463ull;  // "vae-batc"

// Channels of decoder stage k in Factory: w/2 halved k times, kept at 8 or more (ours: a
// floor so CPU-sized widths keep some capacity at full resolution; the paper width never
// reaches it).
int64_t factory_channels(int width, int k) { return std::max<int64_t>(8, (width / 2) >> k); }

}  // namespace

ImageEncoder::ImageEncoder(EnvKind kind, int width, int latent, Rng& rng) {
  int64_t in = 3;
  for (int i = 0; i < 4; ++i) {
    const int64_t out = int64_t(width / 8) << i;
    convs[i] = nn::Conv2d(in, out, 4, 2, 1, false, rng);
    norms[i] = nn::BatchNorm(out);
    in = out;
  }
  const int64_t side = envs::env_spec(kind).image_size / 16;
  const int64_t flat = in * side * side;
  to_mean = nn::Linear(flat, latent, true, rng);
  to_logvar = nn::Linear(flat, latent, true, rng);
}

void ImageEncoder::children(nn::ChildList& out) {
  for (int i = 0; i < 4; ++i) {
    out.emplace_back("conv" + std::to_string(i), &convs[i]);
    out.emplace_back("bn" + std::to_string(i), &norms[i]);
  }
  out.emplace_back("mean", &to_mean);
  out.emplace_back("logvar", &to_logvar);
}

Posterior ImageEncoder::forward(const nn::Var& images) {
  nn::Var h = images;
  for (int i = 0; i < 4; ++i) h = nn::relu(norms[i].forward(convs[i].forward(h)));
  h = nn::flatten(h);
  return {to_mean.forward(h), to_logvar.forward(h)};
}

ImageDecoder::ImageDecoder(EnvKind kind_, int width_, int latent, Rng& rng)
    : kind(kind_), width(width_) {
  if (kind == EnvKind::kSimpleShapes) {
    const int64_t ch[4] = {latent, width, width / 2, width / 4};
    const int kernel[3] = {8, 4, 4}, stride[3] = {1, 2, 2}, pad[3] = {0, 1, 1};
    for (int i = 0; i < 3; ++i) {
      deconvs.emplace_back(ch[i], ch[i + 1], kernel[i], stride[i], pad[i], 0, false, rng);
      norms.emplace_back(ch[i + 1]);
    }
    to_rgb = nn::Conv2d(ch[3], 3, 4, 1, 1, true, rng);
  } else {
    const int64_t c0 = factory_channels(width, 0);
    from_latent = nn::Linear(latent, c0 * 64, true, rng);
    from_latent_norm = nn::BatchNorm(c0);
    for (int i = 0; i < 4; ++i) {
      deconvs.emplace_back(factory_channels(width, i), factory_channels(width, i + 1), 4, 2, 1, 0,
                           false, rng);
      norms.emplace_back(factory_channels(width, i + 1));
    }
    to_rgb = nn::Conv2d(factory_channels(width, 4), 3, 3, 1, 1, true, rng);
  }
}

void ImageDecoder::children(nn::ChildList& out) {
  if (kind == EnvKind::kFactory) {
    out.emplace_back("from_latent", &from_latent);
    out.emplace_back("bn_latent", &from_latent_norm);
  }
  for (size_t i = 0; i < deconvs.size(); ++i) {
    out.emplace_back("deconv" + std::to_string(i), &deconvs[i]);
    out.emplace_back("bn" + std::to_string(i), &norms[i]);
  }
  out.emplace_back("to_rgb", &to_rgb);
}

nn::Var ImageDecoder::forward(const nn::Var& z) {
  const int64_t n = z.dim(0);
  nn::Var h;
  if (kind == EnvKind::kSimpleShapes) {
    h = nn::reshape(z, {n, z.dim(1), 1, 1});
  } else {
    const int64_t c0 = factory_channels(width, 0);
    h = nn::reshape(from_latent.forward(z), {n, c0, 8, 8});
    h = nn::relu(from_latent_norm.forward(h));
  }
  for (size_t i = 0; i < deconvs.size(); ++i) h = nn::relu(norms[i].forward(deconvs[i].forward(h)));
  // Simple Shapes: 32x32 -> 33x33 so the k4 s1 p1 conv lands exactly on 32x32.
  if (kind == EnvKind::kSimpleShapes) h = nn::pad2d(h, 0, 1, 0, 1);
  return nn::sigmoid(to_rgb.forward(h));
}

void VaeNet::children(nn::ChildList& out) {
  out.emplace_back("encoder", &encoder);
  out.emplace_back("decoder", &decoder);
}

nn::Var half_sse_per_item(const nn::Var& prediction, const nn::Var& target,
                          const nn::Tensor* pixel_weights) {
  const nn::Var sse = pixel_weights
                          ? nn::sum(nn::square(prediction - target) * nn::Var(*pixel_weights))
                          : nn::sse_loss(prediction, target);
  return sse * float(0.5 / double(prediction.dim(0)));
}

nn::Var reparameterise(const Posterior& q, Rng& rng) {
  nn::Var noise(nn::Tensor::randn(q.mean.shape(), rng));
  return q.mean + nn::exp(q.logvar * 0.5f) * noise;
}

VaeModel::VaeModel(const VaeConfig& config, uint64_t init_seed)
    : config_(config), kind_(env_kind(config.env)) {
  validate(config_);
  Rng rng(mix_seed(init_seed, kInitStream));
  net_.encoder = ImageEncoder(kind_, config_.width, config_.latent_dim, rng);
  net_.decoder = ImageDecoder(kind_, config_.width, config_.latent_dim, rng);
}

void VaeModel::check_images(const nn::Shape& shape) const {
  const int64_t s = image_size();
  if (shape.size() != 4 || shape[1] != 3 || shape[2] != s || shape[3] != s)
    throw std::invalid_argument("vae: expected images [N, 3, " + std::to_string(s) + ", " +
                                std::to_string(s) + "], got " + nn::shape_string(shape));
}

Posterior VaeModel::encode(const nn::Var& images) const {
  check_images(images.shape());
  return net_.encoder.forward(images);
}

nn::Var VaeModel::decode(const nn::Var& z) const {
  if (z.rank() != 2 || z.dim(1) != latent_dim())
    throw std::invalid_argument("vae decode: expected latents [N, " + std::to_string(latent_dim()) +
                                "], got " + z.shape_string());
  return net_.decoder.forward(z);
}

namespace {

// Applies f to [begin, end) row chunks of x and stacks the results along dim 0.
template <class F>
nn::Tensor map_chunks(const nn::Tensor& x, int64_t chunk, F&& f) {
  const int64_t n = x.dim(0);
  chunk = std::max<int64_t>(1, chunk);
  const int64_t row = n > 0 ? x.numel() / n : 0;
  nn::Tensor out;
  int64_t out_row = 0;
  for (int64_t b = 0; b < n; b += chunk) {
    const int64_t e = std::min(n, b + chunk);
    nn::Shape shape = x.shape();
    shape[0] = e - b;
    nn::Tensor part(shape);
    std::copy_n(x.data() + b * row, (e - b) * row, part.data());
    nn::Tensor y = f(part);
    if (b == 0) {
      nn::Shape full = y.shape();
      full[0] = n;
      out = nn::Tensor(full);
      out_row = y.numel() / (e - b);
    }
    std::copy_n(y.data(), y.numel(), out.data() + b * out_row);
  }
  return out;
}

}  // namespace

nn::Tensor VaeModel::encode_mean(const nn::Tensor& images, int64_t chunk) const {
  check_images(images.shape());
  nn::NoGradGuard no_grad;
  EvalScope eval(net_);
  if (images.dim(0) == 0) return nn::Tensor({0, latent_dim()});
  return map_chunks(images, chunk,
                    [&](const nn::Tensor& part) { return encode(nn::Var(part)).mean.value(); });
}

nn::Tensor VaeModel::decode(const nn::Tensor& latents, int64_t chunk) const {
  nn::NoGradGuard no_grad;
  EvalScope eval(net_);
  const int s = image_size();
  if (latents.rank() == 2 && latents.dim(0) == 0) return nn::Tensor({0, 3, s, s});
  return map_chunks(latents, chunk,
                    [&](const nn::Tensor& part) { return decode(nn::Var(part)).value(); });
}

void VaeModel::save(const std::string& path) const {
  save_model_file(path, "vae", to_json(config_), net_);
}

VaeModel VaeModel::load(const std::string& path) {
  VaeConfig c = vae_config_from_json(read_model_config(path, "vae"), VaeConfig{});
  VaeModel m(c);
  load_model_params(path, m.net_);
  m.set_training(false);
  return m;
}

VaeLosses vae_loss(const VaeModel& vae, const nn::Tensor& images, Rng& noise,
                   const nn::Tensor* pixel_weights) {
  nn::Var x(images);
  const Posterior q = vae.encode(x);
  const nn::Var z = reparameterise(q, noise);
  const nn::Var recon = half_sse_per_item(vae.decode(z), x, pixel_weights);
  const nn::Var kl = nn::mean(nn::gaussian_kl_standard(q.mean, q.logvar));
  return {recon + kl * vae.config().beta, recon, kl};
}

VaeModel train_vae(const envs::Dataset& data, const VaeConfig& config,
                   const TrainOptions& options) {
  validate(config);
  const EnvKind kind = env_kind(config.env);
  if (data.env_name() != config.env)
    throw std::invalid_argument("train_vae: dataset is for '" + data.env_name() +
                                "', config for '" + config.env + "'");
  if (data.image_size() != envs::env_spec(kind).image_size)
    throw std::invalid_argument("train_vae: dataset images are " +
                                std::to_string(data.image_size()) + " pixels, expected " +
                                std::to_string(envs::env_spec(kind).image_size));
  VaeModel vae(config, options.seed);
  nn::AdamOptions adam;
  adam.lr = config.lr;
  nn::Adam optimiser(vae.module().parameters(), adam);
  const std::vector<int64_t> pool(data.u_v().begin(), data.u_v().end());
  BatchSampler sampler(pool, config.batch_size, mix_seed(options.seed, kBatchStream));
  const nlohmann::json cfg = to_json(config);
  // The object's pixels weigh object_weight (re-rendered from each item's raw state).
  const std::unique_ptr<envs::Env> env =
      config.object_weight != 1.0f ? envs::make_env(config.env) : nullptr;

  TrainLoop loop;
  loop.model = "vae";
  loop.total_steps = config.steps;
  loop.step = [&](int64_t step) -> StepLosses {
    const auto items = sampler.batch(step);
    const nn::Tensor images = gather_images(data, items);
    const nn::Tensor weights =
        env ? object_weights(*env, data, items, config.object_weight) : nn::Tensor();
    Rng noise(mix_seed(mix_seed(options.seed, kNoiseStream), uint64_t(step)));
    optimiser.zero_grad();
    const VaeLosses l = vae_loss(vae, images, noise, env ? &weights : nullptr);
    l.total.backward();
    optimiser.step();
    return {{"loss", l.total.item()}, {"recon", l.recon.item()}, {"kl", l.kl.item()}};
  };
  loop.save = [&](const std::string& path, int64_t next) {
    save_training_checkpoint(path, "vae", cfg, vae.module(), optimiser, next);
  };
  loop.load = [&](const std::string& path) {
    const StoredConfigReader read = [](const nlohmann::json& j) {
      return to_json(vae_config_from_json(j, VaeConfig{}));
    };
    return load_training_checkpoint(path, "vae", cfg, read, vae.module(), optimiser,
                                    /*steps_may_grow=*/true);
  };
  vae.set_training(true);
  run_train_loop(loop, options);
  vae.set_training(false);
  return vae;
}

}  // namespace gwrl::models
