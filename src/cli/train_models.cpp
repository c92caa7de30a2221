// `gwrl train vae|gw|avae`: trains a representation model on a dataset directory, writes
// the model, its config, the training metrics (JSON lines), the held-out evaluation and
// the pictures into --out. `gwrl eval vae|gw|avae` re-evaluates a trained model.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

#include "cli/command.h"
#include "cli/setting_flags.h"
#include "envs/dataset.h"
#include "models/latents.h"
#include "models/model_config.h"
#include "models/model_dir.h"
#include "models/model_report.h"
#include "models/model_settings.h"
#include "nn/threads.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

using namespace gwrl::models;
namespace fs = std::filesystem;

void common_options(ArgParser& p) {
  p.option("env", "", environment_help(), true)
      .option("data", "", "dataset directory (from `gwrl dataset`)", true)
      .option("out", "", "output directory", true)
      .option("preset", "cpu", "size preset: " + join_names(preset_names()))
      .option("config", "", "JSON file overriding preset fields")
      .option("seed", "0", "seed of initialisation, batches and noise")
      .option("threads", "0", "compute threads (0: every core)")
      .option("checkpoint-every", "1000", "steps between checkpoints in --out")
      .option("eval-items", "2000", "held-out items used for the evaluation")
      .flag("resume", "continue from --out/checkpoint.gwck if present")
      .flag("no-progress", "no progress bar");
}

// A metrics sink appending JSON lines to a file.
class JsonlSink {
 public:
  explicit JsonlSink(const std::string& path) : out_(path, std::ios::app) {
    if (!out_) throw std::runtime_error("cannot write " + path);
  }
  MetricsSink sink() {
    return [this](int64_t step, std::string_view name, double value) {
      out_ << nlohmann::json{{"step", step}, {"name", std::string(name)}, {"value", value}}.dump()
           << "\n";
      out_.flush();
    };
  }

 private:
  std::ofstream out_;
};

struct Common {
  std::string env, data_dir, out, preset;
  TrainOptions options;
  int64_t eval_items = 2000;
};

int64_t eval_item_count(const ArgParser& p, const std::string& command) {
  const int64_t n = p.get_int("eval-items");
  if (n <= 0) throw UsageError(command + ": --eval-items must be positive");
  return n;
}

// A GW/AVAE choice flag (--variant, --regime) parsed by `parse`; a bad value is a usage error.
template <class Parse>
auto parse_choice(const std::string& command, Parse parse, const std::string& value) {
  try {
    return parse(value);
  } catch (const std::invalid_argument& e) {
    throw UsageError(command + ": " + e.what());
  }
}

Common read_common(const ArgParser& p, const std::string& command) {
  Common c;
  c.env = p.get("env");
  c.data_dir = p.get("data");
  c.out = p.get("out");
  c.preset = p.get("preset");
  try {
    check_preset(c.env, c.preset);
  } catch (const std::invalid_argument& e) {
    throw UsageError(command + ": " + e.what());
  }
  c.options.seed = uint64_t(p.get_int("seed"));
  c.options.progress = !p.get_flag("no-progress");
  c.options.checkpoint_dir = c.out;
  c.options.checkpoint_every = p.get_int("checkpoint-every");
  c.options.resume = p.get_flag("resume");
  c.eval_items = eval_item_count(p, command);
  nn::set_num_threads(int(p.get_int("threads")));
  fs::create_directories(c.out);
  return c;
}

// One flag per setting of the model's table (--width, --steps...), under the table's name.
void setting_options(ArgParser& p, const SettingTable& table) {
  add_setting_flags(p, table, flags_named_as_settings(table), "default: the preset's");
}

// The full GW's cycle weights of its regime (--cycles_full, --cycles_low) as coefficients.
void cycles_as_coefficients(nlohmann::json& flags, const GwConfig& c) {
  const char* name = c.regime == Regime::kFull ? "cycles_full" : "cycles_low";
  if (c.variant == GwVariant::kGw && flags.contains(name))
    flags["coefficients"] = {{"demi_cycle", flags[name]}, {"cycle", flags[name]}};
  flags.erase("cycles_full");
  flags.erase("cycles_low");
}

// The preset with --config's fields and the setting flags over it, validated.
template <class Config, class FromJson>
Config final_config(const ArgParser& p, const std::string& command, Config config,
                    FromJson from_json, const SettingTable& table) {
  if (p.given("config"))
    config = from_json(read_json_file(p.get("config")), config, p.get("config"));
  nlohmann::json flags = read_setting_flags(p, table, flags_named_as_settings(table),
                                            nlohmann::json::object(), command);
  if constexpr (std::is_same_v<Config, GwConfig>) cycles_as_coefficients(flags, config);
  try {
    return from_json(flags, config, "");
  } catch (const SettingError& e) {
    throw UsageError(command + ": --" + e.field + ": " + e.message);
  }
}

envs::Dataset open_dataset(const Common& c) {
  envs::Dataset data(c.data_dir);
  if (data.env_name() != c.env)
    throw std::runtime_error("dataset is for '" + data.env_name() + "', --env is '" + c.env + "'");
  return data;
}

// Sends the training metrics to --out/metrics.jsonl; the returned sink must outlive the
// training.
std::unique_ptr<JsonlSink> start_metrics(Common& c) {
  auto sink = std::make_unique<JsonlSink>(c.out + "/metrics.jsonl");
  c.options.metrics = sink->sink();
  return sink;
}

void print_metrics(const Metrics& m) {
  for (const auto& [k, v] : m) std::printf("  %-40s %.6g\n", k.c_str(), v);
}

// The linear probe's rows side by side: metric, probe, constant prediction.
void print_probe(const Metrics& m) {
  auto get = [&m](const std::string& name) {
    for (const auto& [k, v] : m)
      if (k == name) return v;
    return 0.0;
  };
  std::printf("linear probe of the latent (ridge; held-out items where the object is visible):\n");
  std::printf("  %-28s %12s %12s %12s\n", "", "probe", "constant", "ideal code");
  for (const auto& [k, v] : m)
    if (k.rfind("probe/", 0) == 0)
      std::printf("  %-28s %12.4g %12.4g %12.4g\n", k.substr(6).c_str(), v,
                  get("probe_constant/" + k.substr(6)), get("probe_reference/" + k.substr(6)));
  std::printf("  items: %g training, %g held-out (%g without the object in view)\n",
              get("probe_items/train"), get("probe_items/test"),
              get("probe_items/test_not_visible"));
}

// The VAE's cached latents (latents.bin) when they match it and the dataset, else none:
// the probe then encodes the items it needs.
std::optional<nn::Tensor> existing_latents(const VaeModel& vae, const envs::Dataset& data,
                                           const std::string& dir) {
  const std::string path = dir + "/" + kLatentsFile;
  if (!fs::exists(path)) return std::nullopt;
  try {
    return load_latents(path, latents_key(vae, data));
  } catch (const std::runtime_error&) {
    return std::nullopt;
  }
}

// The report as `gwrl train` and `gwrl eval` print it: the metrics, then the VAE's linear
// probe as a table of its own.
void print_report(const char* model, int64_t items, const Metrics& m) {
  std::printf("%s held-out evaluation (%lld items):\n", model, (long long)items);
  Metrics rest;
  for (const auto& kv : m)
    if (kv.first.rfind("probe", 0) != 0) rest.push_back(kv);
  print_metrics(rest);
  if (rest.size() != m.size()) print_probe(m);
}

// The number of held-out items evaluation_items gives for a request of `n`.
int64_t report_items(const envs::Dataset& data, int64_t n) {
  return int64_t(evaluation_items(data, n).size());
}

int run_train_vae(const std::vector<std::string>& args) {
  const std::string cmd = "gwrl train vae";
  ArgParser p(cmd, "train the image beta-VAE of an environment");
  common_options(p);
  setting_options(p, vae_settings());
  if (!p.parse(args)) return 0;
  Common c = read_common(p, cmd);
  const VaeConfig config =
      final_config(p, cmd, vae_preset(c.env, c.preset), vae_config_from_json, vae_settings());
  const envs::Dataset data = open_dataset(c);
  const auto sink = start_metrics(c);
  const TrainedVae t = train_vae_into(c.out, data, config, c.options, c.eval_items);
  std::printf("vae: %lld parameters, saved %s/%s\n", (long long)t.model.parameter_count(),
              c.out.c_str(), kVaeFile);
  print_report("vae", report_items(data, c.eval_items), t.report);
  return 0;
}

int run_train_gw(const std::vector<std::string>& args) {
  const std::string cmd = "gwrl train gw";
  ArgParser p(cmd, "train a Global Workspace on the VAE latents of a dataset");
  common_options(p);
  p.option("vae", "", "directory of the trained VAE (from `gwrl train vae`)", true)
      .option("variant", "gw", "gw | gw_nocycle | clip")
      .option("regime", "full", "full | low");
  setting_options(p, gw_settings());
  if (!p.parse(args)) return 0;
  Common c = read_common(p, cmd);
  const GwVariant variant = parse_choice(cmd, gw_variant, p.get("variant"));
  const Regime reg = parse_choice(cmd, regime, p.get("regime"));
  const GwConfig config = final_config(p, cmd, gw_preset(c.env, c.preset, variant, reg),
                                       gw_config_from_json, gw_settings());
  const envs::Dataset data = open_dataset(c);
  const VaeLatents vae = load_vae_latents(p.get("vae"), data, true, c.options.progress);
  const auto sink = start_metrics(c);
  const TrainedGw t = train_gw_into(c.out, vae, data, config, c.options, c.eval_items);
  std::printf("gw (%s, %s): %lld parameters, saved %s/%s\n", gw_variant_name(variant).c_str(),
              regime_name(reg).c_str(), (long long)t.model.parameter_count(), c.out.c_str(),
              kGwFile);
  print_report("gw", report_items(data, c.eval_items), t.report);
  return 0;
}

int run_train_avae(const std::vector<std::string>& args) {
  const std::string cmd = "gwrl train avae";
  ArgParser p(cmd, "train the AVAE baseline (vision VAE + attribute VAE) on paired data");
  common_options(p);
  p.option("regime", "full", "full | low");
  setting_options(p, avae_settings());
  if (!p.parse(args)) return 0;
  Common c = read_common(p, cmd);
  const Regime reg = parse_choice(cmd, regime, p.get("regime"));
  const AvaeConfig config =
      final_config(p, cmd, avae_preset(c.env, c.preset), avae_config_from_json, avae_settings());
  const envs::Dataset data = open_dataset(c);
  const auto sink = start_metrics(c);
  const TrainedAvae t = train_avae_into(c.out, data, reg, config, c.options, c.eval_items);
  std::printf("avae (%s): %lld parameters, saved %s/%s\n", regime_name(reg).c_str(),
              (long long)t.model.parameter_count(), c.out.c_str(), kAvaeFile);
  print_report("avae", report_items(data, c.eval_items), t.report);
  return 0;
}

// `gwrl eval vae|gw|avae --data DIR --model DIR [--vae DIR]`: evaluation and pictures again.
int run_eval(const std::string& kind, const std::vector<std::string>& args) {
  const std::string cmd = "gwrl eval " + kind;
  ArgParser p(cmd, "evaluate a trained " + kind + " on the dataset's held-out split");
  p.option("data", "", "dataset directory", true)
      .option("model", "", "directory of the trained model (its --out)", true)
      .option("eval-items", "2000", "held-out items used for the evaluation")
      .option("threads", "0", "compute threads (0: every core)");
  if (kind == "gw") p.option("vae", "", "directory of the VAE the GW was trained on", true);
  if (!p.parse(args)) return 0;
  nn::set_num_threads(int(p.get_int("threads")));
  const envs::Dataset data(p.get("data"));
  const std::string dir = p.get("model");
  const int64_t n = eval_item_count(p, cmd);
  const std::vector<int64_t> items = evaluation_items(data, n);
  Metrics report;
  if (kind == "vae") {
    const VaeModel vae = VaeModel::load(dir + "/" + kVaeFile);
    const std::optional<nn::Tensor> latents = existing_latents(vae, data, dir);
    report = write_vae_report(vae, data, items, dir, latents ? &*latents : nullptr);
  } else if (kind == "gw") {
    const VaeLatents vae = load_vae_latents(p.get("vae"), data, true, true);
    report =
        write_gw_report(GwModel::load(dir + "/" + kGwFile), vae.vae, vae.latents, data, items, dir);
  } else {
    report = write_avae_report(AvaeModel::load(dir + "/" + kAvaeFile), data, items, dir);
  }
  print_report(kind.c_str(), int64_t(items.size()), report);
  return 0;
}

const CommandRegistrar kTrainVae{{"train vae", "train the image beta-VAE", run_train_vae}};
const CommandRegistrar kTrainGw{
    {"train gw", "train a Global Workspace (gw, gw_nocycle, clip)", run_train_gw}};
const CommandRegistrar kTrainAvae{{"train avae", "train the AVAE baseline", run_train_avae}};
const CommandRegistrar kEvalVae{{"eval vae", "evaluate a trained VAE, redraw its pictures",
                                 [](const auto& a) { return run_eval("vae", a); }}};
const CommandRegistrar kEvalGw{{"eval gw", "evaluate a trained GW, redraw its pictures",
                                [](const auto& a) { return run_eval("gw", a); }}};
const CommandRegistrar kEvalAvae{{"eval avae", "evaluate a trained AVAE, redraw its pictures",
                                  [](const auto& a) { return run_eval("avae", a); }}};

}  // namespace
}  // namespace gwrl::cli
