// Model configurations: environments, variants, regimes, the paper's coefficient table, the
// presets and the former field names (docs/design.md sections 4-6); the JSON reading is
// model_settings.cpp's, through the settings tables.
#include "models/model_config.h"

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "models/model_settings.h"
#include "util/config_reader.h"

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

void check_preset(const std::string& env, const std::string& preset) {
  const auto names = preset_names();
  if (std::find(names.begin(), names.end(), preset) == names.end())
    throw std::invalid_argument("unknown preset '" + preset + "' (known: " + join_names(names) +
                                ")");
  env_kind(env);  // throws naming the known environments
}

// `cpu` is the settings tables' defaults, `paper` their paper overrides (model_settings.cpp).
VaeConfig vae_preset(const std::string& env, const std::string& preset) {
  check_preset(env, preset);
  return vae_config(env, vae_settings().read(preset_overrides("vae", env, preset), "",
                                             vae_settings().defaults(env)));
}

GwConfig gw_preset(const std::string& env, const std::string& preset, GwVariant variant, Regime r) {
  check_preset(env, preset);
  return gw_config(
      env, variant, r,
      gw_settings().read(preset_overrides("gw", env, preset), "", gw_settings().defaults(env)));
}

AvaeConfig avae_preset(const std::string& env, const std::string& preset) {
  check_preset(env, preset);
  return avae_config(env, avae_settings().read(preset_overrides("avae", env, preset), "",
                                               avae_settings().defaults(env)));
}

json current_names(const json& j) {
  static const FormerNames former = {{"latent_dim", "latent"},
                                     {"gw_dim", "size"},
                                     {"attr_hidden", "hidden"},
                                     {"cross_kl", "lambda"}};
  json out = with_current_names(j, former);
  if (!out.is_object()) return out;
  // The GW's schedule was a string before it became the cosine_lr setting.
  if (out.contains("lr_schedule") &&
      (out["lr_schedule"] == "cosine" || out["lr_schedule"] == "constant")) {
    out["cosine_lr"] = out["lr_schedule"] == "cosine" ? 1 : 0;
    out.erase("lr_schedule");
  }
  if (out.contains("config")) out["config"] = current_names(out["config"]);  // a checkpoint's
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
