// Global Workspace model, regimes and trainer (docs/design.md section 5).
#include "models/gw.h"

#include <algorithm>
#include <stdexcept>

#include "models/gw_losses.h"
#include "models/image_batch.h"
#include "models/model_io.h"
#include "nn/ops.h"

namespace gwrl::models {

namespace {

constexpr uint64_t kInitStream = 0x67772d696e697421ull;    // "gw-init!"
constexpr uint64_t kPairedStream = 0x67772d7061697265ull;  // "gw-paire"
constexpr uint64_t kVStream = 0x67772d762d626174ull;       // "gw-v-bat"
constexpr uint64_t kAttrStream = 0x67772d6174747262ull;    // "gw-attrb"

}  // namespace

Modality modality(const std::string& name) {
  if (name == "v") return Modality::kV;
  if (name == "attr") return Modality::kAttr;
  throw std::invalid_argument("unknown modality '" + name + "' (known: v, attr)");
}

std::string modality_name(Modality m) { return m == Modality::kV ? "v" : "attr"; }

GwModel::GwModel(const GwConfig& config, int v_dim, uint64_t init_seed)
    : config_(config), layout_(models::attr_layout(env_kind(config.env))), v_dim_(v_dim) {
  validate(config_);
  if (v_dim <= 0) throw std::invalid_argument("GwModel: v_dim must be > 0");
  Rng rng(mix_seed(init_seed, kInitStream));
  const int64_t g = config_.gw_dim;
  auto mlp = [&](int64_t in, int64_t out) {
    std::vector<int64_t> sizes = {in};
    for (int l = 0; l < config_.layers; ++l) sizes.push_back(config_.hidden);
    sizes.push_back(out);
    return nn::Mlp(sizes, nn::Activation::kRelu, false, rng);
  };
  net_.encoder_v = mlp(v_dim_, g);
  net_.encoder_attr = mlp(layout_.dim(), g);
  net_.decoder_v = mlp(g, v_dim_);
  net_.decoder_attr = mlp(g, layout_.dim());
}

void GwNet::children(nn::ChildList& out) {
  out.emplace_back("encoder_v", &encoder_v);
  out.emplace_back("encoder_attr", &encoder_attr);
  out.emplace_back("decoder_v", &decoder_v);
  out.emplace_back("decoder_attr", &decoder_attr);
}

void GwModel::check_input(Modality m, const nn::Var& x, const char* what) const {
  const int d = what[0] == 'e' ? input_dim(m) : gw_dim();
  if (x.rank() != 2 || x.dim(1) != d)
    throw std::invalid_argument(std::string("gw ") + what + "(" + modality_name(m) +
                                "): expected [N, " + std::to_string(d) + "], got " +
                                x.shape_string());
}

nn::Var GwModel::encode(Modality m, const nn::Var& x) const {
  check_input(m, x, "encode");
  return nn::tanh((m == Modality::kV ? net_.encoder_v : net_.encoder_attr).forward(x));
}

nn::Var GwModel::decode_raw(Modality m, const nn::Var& z) const {
  check_input(m, z, "decode");
  if (m == Modality::kV) return net_.decoder_v.forward(z);
  const nn::Var out = net_.decoder_attr.forward(z);
  const int64_t d = layout_.dim();
  if (layout_.classes == 0) return nn::tanh(out);
  return nn::concat({nn::log_softmax(nn::slice(out, 1, 0, layout_.classes), 1),
                     nn::tanh(nn::slice(out, 1, layout_.classes, d))},
                    1);
}

nn::Var GwModel::decode(Modality m, const nn::Var& z) const {
  const nn::Var raw = decode_raw(m, z);
  if (m == Modality::kV || layout_.classes == 0) return raw;
  return nn::concat({nn::exp(nn::slice(raw, 1, 0, layout_.classes)),
                     nn::slice(raw, 1, layout_.classes, layout_.dim())},
                    1);
}

nn::Tensor GwModel::encode(Modality m, const nn::Tensor& x) const {
  nn::NoGradGuard no_grad;
  return encode(m, nn::Var(x)).value();
}

nn::Tensor GwModel::decode(Modality m, const nn::Tensor& z) const {
  nn::NoGradGuard no_grad;
  return decode(m, nn::Var(z)).value();
}

nn::Tensor GwModel::translate(Modality from, Modality to, const nn::Tensor& x) const {
  nn::NoGradGuard no_grad;
  return decode(to, encode(from, nn::Var(x))).value();
}

void GwModel::save(const std::string& path) const {
  nlohmann::json meta = to_json(config_);
  save_model_file(path, "gw", {{"config", meta}, {"v_dim", v_dim_}}, net_);
}

GwModel GwModel::load(const std::string& path) {
  const nlohmann::json meta = read_model_config(path, "gw");
  const GwConfig c = gw_config_from_json(meta.at("config"), GwConfig{});
  GwModel m(c, meta.at("v_dim").get<int>());
  load_model_params(path, m.net_);
  return m;
}

GwCoefficients coefficients_at(const GwConfig& config, int64_t step) {
  GwCoefficients k = config.coefficients;
  const double ramp_steps = double(config.cycle_warmup) * double(config.steps);
  if (ramp_steps > 0) k.cycle *= float(std::min(1.0, double(step) / ramp_steps));
  return k;
}

TrainingSets training_sets(const envs::Dataset& data, Regime r) {
  TrainingSets s;
  s.u_v.assign(data.u_v().begin(), data.u_v().end());
  s.u_attr.assign(data.u_attr().begin(), data.u_attr().end());
  if (r == Regime::kFull) {
    s.paired = s.u_v;
    return s;
  }
  const double fraction = envs::env_spec(data.env_name()).low_paired_fraction;
  if (std::abs(data.paired_fraction() - fraction) < 1e-12) {
    s.paired.assign(data.paired().begin(), data.paired().end());
  } else {
    envs::DatasetSpec spec;
    spec.size = data.train_size();
    spec.held_out_size = data.size() - data.train_size();
    spec.paired_fraction = fraction;
    spec.seed = data.seed();
    s.paired = envs::make_dataset_splits(spec).paired;
  }
  if (s.paired.empty())
    throw std::invalid_argument("the low regime of this dataset has no paired items (" +
                                std::to_string(data.train_size()) + " training items)");
  return s;
}

GwModel train_gw(const nn::Tensor& v_latents, const envs::Dataset& data, const GwConfig& config,
                 const TrainOptions& options) {
  validate(config);
  if (data.env_name() != config.env)
    throw std::invalid_argument("train_gw: dataset is for '" + data.env_name() + "', config for '" +
                                config.env + "'");
  if (v_latents.rank() != 2 || v_latents.dim(0) != data.size())
    throw std::invalid_argument("train_gw: expected latents [" + std::to_string(data.size()) +
                                ", D] (one per dataset item), got " + v_latents.shape_string());
  GwModel gw(config, int(v_latents.dim(1)), options.seed);
  const TrainingSets sets = training_sets(data, config.regime);
  nn::AdamOptions adam;
  adam.lr = config.lr;
  nn::Adam optimiser(gw.module().parameters(), adam);
  const nn::LrSchedule schedule =
      config.lr_schedule == "cosine"
          ? nn::LrSchedule::cosine(config.lr, std::max<int64_t>(1, config.steps))
          : nn::LrSchedule::constant(config.lr);
  BatchSampler paired(sets.paired, config.batch_size, mix_seed(options.seed, kPairedStream));
  BatchSampler u_v(sets.u_v, config.batch_size, mix_seed(options.seed, kVStream));
  BatchSampler u_attr(sets.u_attr, config.batch_size, mix_seed(options.seed, kAttrStream));
  const nlohmann::json cfg = {{"config", to_json(config)}, {"v_dim", gw.v_dim()}};

  TrainLoop loop;
  loop.model = "gw";
  loop.total_steps = config.steps;
  loop.step = [&](int64_t step) -> StepLosses {
    GwBatch b;
    const std::vector<int64_t> p = paired.batch(step);
    b.paired_v = gather_rows(v_latents, p);
    b.paired_attr = gather_attrs(data, p);
    b.v = gather_rows(v_latents, u_v.batch(step));
    b.attr = gather_attrs(data, u_attr.batch(step));
    optimiser.set_lr(schedule.at(step));
    optimiser.zero_grad();
    const GwLosses l = gw_losses(gw, b, coefficients_at(config, step));
    l.total.backward();
    optimiser.step();
    StepLosses out = {{"loss", l.total.item()}};
    if (l.translation.defined()) out.emplace_back("translation", l.translation.item());
    if (l.contrastive.defined()) out.emplace_back("contrastive", l.contrastive.item());
    if (l.demi_cycle.defined()) out.emplace_back("demi_cycle", l.demi_cycle.item());
    if (l.cycle.defined()) out.emplace_back("cycle", l.cycle.item());
    return out;
  };
  loop.save = [&](const std::string& path, int64_t next) {
    save_training_checkpoint(path, "gw", cfg, gw.module(), optimiser, next);
  };
  loop.load = [&](const std::string& path) {
    const StoredConfigReader read = [](const nlohmann::json& j) {
      nlohmann::json out = j;
      out["config"] = to_json(gw_config_from_json(j.at("config"), GwConfig{}));
      return out;
    };
    return load_training_checkpoint(
        path, "gw", cfg, read, gw.module(), optimiser,
        /*steps_may_grow=*/config.lr_schedule == "constant" && config.cycle_warmup == 0);
  };
  run_train_loop(loop, options);
  return gw;
}

}  // namespace gwrl::models
