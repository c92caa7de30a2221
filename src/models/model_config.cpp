// Model configurations: presets, the paper's coefficient table and JSON parsing with
// per-field validation (docs/design.md sections 4-6).
#include "models/model_config.h"

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>

#include "models/model_settings.h"

namespace gwrl::models {

using nlohmann::json;

EnvKind env_kind(const std::string& env_name) { return envs::env_spec(env_name).id; }

std::string env_name(EnvKind kind) { return envs::env_spec(kind).name; }

AttrLayout attr_layout(EnvKind kind) {
  const envs::EnvSpec& spec = envs::env_spec(kind);
  return {spec.attr_classes, spec.attr_continuous()};
}

GwVariant gw_variant(const std::string& name) {
  if (name == "gw") return GwVariant::kGw;
  if (name == "gw_nocycle") return GwVariant::kGwNoCycle;
  if (name == "clip") return GwVariant::kClip;
  throw std::invalid_argument("unknown GW variant '" + name + "' (known: gw, gw_nocycle, clip)");
}

std::string gw_variant_name(GwVariant variant) {
  switch (variant) {
    case GwVariant::kGw:
      return "gw";
    case GwVariant::kGwNoCycle:
      return "gw_nocycle";
    case GwVariant::kClip:
      return "clip";
  }
  return "?";
}

Regime regime(const std::string& name) {
  if (name == "full") return Regime::kFull;
  if (name == "low") return Regime::kLow;
  throw std::invalid_argument("unknown data regime '" + name + "' (known: full, low)");
}

std::string regime_name(Regime r) { return r == Regime::kFull ? "full" : "low"; }

GwCoefficients paper_coefficients(EnvKind kind, GwVariant variant, Regime r) {
  switch (variant) {
    case GwVariant::kGwNoCycle:
      return {1.0f, 0.1f, 0.0f, 0.0f};
    case GwVariant::kClip:
      return {0.0f, 1.0f, 0.0f, 0.0f};
    case GwVariant::kGw:
      break;
  }
  float cycles = 0.0f;
  if (kind == EnvKind::kSimpleShapes)
    cycles = r == Regime::kFull ? 5.0f : 10.0f;
  else
    cycles = r == Regime::kFull ? 1.0f : 5.0f;
  return {1.0f, 0.1f, cycles, cycles};
}

std::vector<std::string> preset_names() { return {"cpu", "paper"}; }

namespace {

// A known preset for a known environment (env_kind throws naming the known ones).
void check_preset(const std::string& env, const std::string& preset) {
  if (preset != "cpu" && preset != "paper")
    throw std::invalid_argument("unknown preset '" + preset + "' (known: cpu, paper)");
  env_kind(env);
}

}  // namespace

// `cpu` is the settings tables' defaults (model_settings.cpp); `paper` the paper's sizes.
VaeConfig vae_preset(const std::string& env, const std::string& preset) {
  check_preset(env, preset);
  VaeConfig c = vae_config(env, vae_settings().defaults(env));
  if (preset == "paper") {
    c.width = 1024;
    c.batch_size = 64;
    c.steps = 100000;
    c.lr = 1e-3f;
  }
  return c;
}

GwConfig gw_preset(const std::string& env, const std::string& preset, GwVariant variant, Regime r) {
  check_preset(env, preset);
  GwConfig c = gw_config(env, variant, r, gw_settings().defaults(env));
  if (preset == "paper") {
    const bool shapes = env_kind(env) == EnvKind::kSimpleShapes;
    c.coefficients = paper_coefficients(env_kind(env), variant, r);
    c.hidden = shapes ? 128 : 512;
    c.layers = shapes ? 3 : 5;
    c.batch_size = 2056;
    c.steps = 100000;
    c.lr = 1e-3f;
    c.lr_schedule = "constant";
    c.cycle_warmup = 0.0f;
  }
  return c;
}

AvaeConfig avae_preset(const std::string& env, const std::string& preset) {
  check_preset(env, preset);
  AvaeConfig c = avae_config(env, avae_settings().defaults(env));
  if (preset == "paper") {
    c.width = 1024;
    c.attr_hidden = env_kind(env) == EnvKind::kSimpleShapes ? 128 : 512;
    c.batch_size = 64;
    c.steps = 100000;
  }
  return c;
}

// ---- JSON ----

namespace {

// Reads the fields of one config object, remembering which were consumed so unknown
// (misspelt) fields can be refused by name.
class FieldReader {
 public:
  FieldReader(const json& j, std::string what) : j_(j), what_(std::move(what)) {
    if (!j.is_object()) throw std::invalid_argument(what_ + ": expected a JSON object");
  }

  template <typename T>
  void read(const char* name, T& out) {
    seen_.insert(name);
    auto it = j_.find(name);
    if (it == j_.end()) return;
    try {
      if constexpr (std::is_same_v<T, std::string>) {
        if (!it->is_string()) throw std::invalid_argument("a string");
      } else if constexpr (std::is_integral_v<T>) {
        if (!it->is_number_integer()) throw std::invalid_argument("an integer");
      } else {
        if (!it->is_number()) throw std::invalid_argument("a number");
      }
      out = it->get<T>();
    } catch (const std::exception& e) {
      throw std::invalid_argument(what_ + ": '" + name + "' must be " + e.what() + ", got " +
                                  it->dump());
    }
  }

  const json* object(const char* name) {
    seen_.insert(name);
    auto it = j_.find(name);
    if (it == j_.end()) return nullptr;
    if (!it->is_object())
      throw std::invalid_argument(what_ + ": '" + name + "' must be an object, got " + it->dump());
    return &*it;
  }

  void refuse_unknown() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!seen_.count(it.key()))
        throw std::invalid_argument(what_ + ": unknown field '" + it.key() + "'");
  }

 private:
  const json& j_;
  std::string what_;
  std::set<std::string> seen_;
};

template <typename T>
void require(bool ok, const std::string& what, const std::string& field, const std::string& rule,
             T value) {
  if (ok) return;
  std::ostringstream s;
  s << what << ": '" << field << "' must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

void check_env(const std::string& what, const std::string& env) {
  try {
    env_kind(env);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(what + ": 'env': " + e.what());
  }
}

// Each config's plain fields, named once for to_json and the *_from_json readers. `C` is
// the config or a const one; the order is the reading order, so with several bad fields
// the first listed is the one reported.
template <class C, class Visit>
void coefficient_fields(C& k, Visit&& visit) {
  visit("translation", k.translation);
  visit("contrastive", k.contrastive);
  visit("demi_cycle", k.demi_cycle);
  visit("cycle", k.cycle);
}

template <class C, class Visit>
void vae_fields(C& c, Visit&& visit) {
  visit("env", c.env);
  visit("latent", c.latent_dim);
  visit("width", c.width);
  visit("beta", c.beta);
  visit("lr", c.lr);
  visit("batch_size", c.batch_size);
  visit("steps", c.steps);
}

// After env, variant, regime and coefficients, which need more than a plain read.
template <class C, class Visit>
void gw_plain_fields(C& c, Visit&& visit) {
  visit("size", c.gw_dim);
  visit("hidden", c.hidden);
  visit("layers", c.layers);
  visit("contrastive_scale", c.contrastive_scale);
  visit("lr", c.lr);
  visit("cycle_warmup", c.cycle_warmup);
  visit("batch_size", c.batch_size);
  visit("steps", c.steps);
}

template <class C, class Visit>
void avae_fields(C& c, Visit&& visit) {
  visit("env", c.env);
  visit("latent", c.latent_dim);
  visit("width", c.width);
  visit("hidden", c.attr_hidden);
  visit("beta", c.beta);
  visit("lambda", c.cross_kl);
  visit("attr_recon_weight", c.attr_recon_weight);
  visit("lr", c.lr);
  visit("batch_size", c.batch_size);
  visit("steps", c.steps);
}

auto json_writer(json& j) {
  return [&j](const char* name, const auto& value) { j[name] = value; };
}

auto json_reader(FieldReader& r) {
  return [&r](const char* name, auto& value) { r.read(name, value); };
}

// The image VAE's sizes, as the VAE and the AVAE's vision half both have them.
template <class Config>
void check_image_vae(const Config& c, const std::string& w) {
  require(c.latent_dim > 0, w, "latent", "> 0", c.latent_dim);
  require(c.width >= 8 && c.width % 8 == 0, w, "width", "a positive multiple of 8", c.width);
}

// `batch_rule` is the rule as the error states it (the VAEs name their batch norm).
template <class Config>
void check_optimiser(const Config& c, const std::string& w, const char* batch_rule) {
  require(c.lr > 0 && std::isfinite(c.lr), w, "lr", "> 0", c.lr);
  require(c.batch_size >= 2, w, "batch_size", batch_rule, c.batch_size);
  require(c.steps >= 0, w, "steps", ">= 0", c.steps);
}

}  // namespace

void validate(const VaeConfig& c) {
  const std::string w = "vae config";
  check_env(w, c.env);
  check_image_vae(c, w);
  require(c.beta >= 0 && std::isfinite(c.beta), w, "beta", ">= 0", c.beta);
  check_optimiser(c, w, ">= 2 (batch norm)");
}

void validate(const GwConfig& c) {
  const std::string w = "gw config";
  check_env(w, c.env);
  coefficient_fields(c.coefficients, [&](const char* name, float v) {
    require(v >= 0 && std::isfinite(v), w, std::string("coefficients.") + name, ">= 0", v);
  });
  require(c.gw_dim > 0, w, "size", "> 0", c.gw_dim);
  require(c.hidden > 0, w, "hidden", "> 0", c.hidden);
  require(c.layers >= 0, w, "layers", ">= 0", c.layers);
  require(c.contrastive_scale > 0 && std::isfinite(c.contrastive_scale), w, "contrastive_scale",
          "> 0", c.contrastive_scale);
  if (c.lr_schedule != "constant" && c.lr_schedule != "cosine")
    throw std::invalid_argument(w + ": lr_schedule must be \"constant\" or \"cosine\" (got \"" +
                                c.lr_schedule + "\")");
  require(c.cycle_warmup >= 0 && c.cycle_warmup <= 1, w, "cycle_warmup", "in [0, 1]",
          c.cycle_warmup);
  check_optimiser(c, w, ">= 2");
}

void validate(const AvaeConfig& c) {
  const std::string w = "avae config";
  check_env(w, c.env);
  check_image_vae(c, w);
  require(c.attr_hidden > 0, w, "hidden", "> 0", c.attr_hidden);
  require(c.beta >= 0 && std::isfinite(c.beta), w, "beta", ">= 0", c.beta);
  require(c.cross_kl >= 0 && std::isfinite(c.cross_kl), w, "lambda", ">= 0", c.cross_kl);
  require(c.attr_recon_weight >= 0 && std::isfinite(c.attr_recon_weight), w, "attr_recon_weight",
          ">= 0", c.attr_recon_weight);
  check_optimiser(c, w, ">= 2 (batch norm)");
}

json to_json(const VaeConfig& c) {
  json j = json::object();
  vae_fields(c, json_writer(j));
  return j;
}

json to_json(const GwConfig& c) {
  json coefficients = json::object();
  coefficient_fields(c.coefficients, json_writer(coefficients));
  json j = {{"env", c.env},
            {"variant", gw_variant_name(c.variant)},
            {"regime", regime_name(c.regime)},
            {"coefficients", coefficients}};
  gw_plain_fields(c, json_writer(j));
  j["cosine_lr"] = c.lr_schedule == "cosine" ? 1 : 0;
  return j;
}

json to_json(const AvaeConfig& c) {
  json j = json::object();
  avae_fields(c, json_writer(j));
  return j;
}

VaeConfig vae_config_from_json(const json& j, VaeConfig c) {
  const json named = current_names(j);
  FieldReader r(named, "vae config");
  vae_fields(c, json_reader(r));
  r.refuse_unknown();
  validate(c);
  return c;
}

GwConfig gw_config_from_json(const json& j, GwConfig c) {
  const json named = current_names(j);
  FieldReader r(named, "gw config");
  r.read("env", c.env);
  std::string variant = gw_variant_name(c.variant), reg = regime_name(c.regime);
  r.read("variant", variant);
  r.read("regime", reg);
  try {
    c.variant = gw_variant(variant);
    c.regime = regime(reg);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("gw config: ") + e.what());
  }
  if (const json* k = r.object("coefficients")) {
    FieldReader kr(*k, "gw config coefficients");
    coefficient_fields(c.coefficients, json_reader(kr));
    kr.refuse_unknown();
  }
  gw_plain_fields(c, json_reader(r));
  int cosine = c.lr_schedule == "cosine" ? 1 : 0;
  r.read("cosine_lr", cosine);
  if (cosine != 0 && cosine != 1)
    throw std::invalid_argument("gw config: 'cosine_lr' must be 0 or 1, got " +
                                std::to_string(cosine));
  c.lr_schedule = cosine ? "cosine" : "constant";
  r.refuse_unknown();
  validate(c);
  return c;
}

AvaeConfig avae_config_from_json(const json& j, AvaeConfig c) {
  const json named = current_names(j);
  FieldReader r(named, "avae config");
  avae_fields(c, json_reader(r));
  r.refuse_unknown();
  validate(c);
  return c;
}

json current_names(const json& j) {
  if (!j.is_object()) return j;
  static const std::map<std::string, std::string> former = {{"latent_dim", "latent"},
                                                            {"gw_dim", "size"},
                                                            {"attr_hidden", "hidden"},
                                                            {"cross_kl", "lambda"}};
  json out = json::object();
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto f = former.find(it.key());
    if (it.key() == "lr_schedule" && (*it == "cosine" || *it == "constant"))
      out["cosine_lr"] = *it == "cosine" ? 1 : 0;
    else if (it.key() == "config")
      out["config"] = current_names(*it);
    else
      out[f == former.end() ? it.key() : f->second] = *it;
  }
  return out;
}

json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw std::runtime_error("cannot parse JSON in " + path + ": " + e.what());
  }
}

void write_json_file(const std::string& path, const json& j) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("error writing " + path);
}

}  // namespace gwrl::models
