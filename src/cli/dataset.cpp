// `gwrl dataset`: generates an environment's multimodal dataset (docs/datasets.md).
#include "envs/dataset.h"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "cli/setting_flags.h"
#include "envs/dataset_settings.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

// The dataset stage's settings as flags: their help, range and default come from its table,
// as the experiment config reads them.
const std::vector<SettingFlag>& dataset_flags() {
  static const std::vector<SettingFlag> f = {
      {"size", "size"}, {"held-out", "held_out"}, {"out-of-view", "out_of_view"}};
  return f;
}

int run_dataset(const std::vector<std::string>& args) {
  const std::string cmd = "gwrl dataset";
  ArgParser p(cmd, "generate a dataset: images, attributes, states, U_v/U_attr/M");
  p.option("env", "simple-shapes", environment_help());
  add_setting_flags(p, envs::dataset_settings(), dataset_flags(), "default: the table's");
  p.option("paired-fraction", "1", "fraction of training items in M: 1 full, 0.01 low")
      .option("seed", "0", "generation seed")
      .option("threads", "1", "worker threads (the data does not depend on it)")
      .option("out", "", "output directory", true)
      .flag("no-progress", "no progress bar");
  if (!p.parse(args)) return 0;
  if (!p.given("size")) throw UsageError(cmd + ": --size is required");
  const nlohmann::json settings =
      read_setting_flags(p, envs::dataset_settings(), dataset_flags(),
                         envs::dataset_settings().defaults_json(p.get("env")), cmd);
  envs::DatasetSpec spec;
  spec.size = settings.at("size").get<int64_t>();
  spec.held_out_size = settings.at("held_out").get<int64_t>();
  spec.out_of_view = settings.at("out_of_view").get<double>();
  spec.paired_fraction = p.get_double("paired-fraction");
  spec.seed = uint64_t(p.get_int("seed"));
  spec.threads = int(p.get_int("threads"));
  if (!(spec.paired_fraction >= 0 && spec.paired_fraction <= 1))
    throw UsageError(cmd + ": --paired-fraction must be in [0, 1]");
  if (spec.threads <= 0) throw UsageError(cmd + ": --threads must be positive");
  auto env = envs::make_env(p.get("env"));
  const std::string out = p.get("out");
  envs::generate_dataset(*env, spec, out, !p.get_flag("no-progress"));
  const envs::Dataset ds(out);
  std::printf(
      "%s: %lld items (%lld training, %zu held out), |M| = %zu, images %dx%d, %d attributes\n",
      out.c_str(), (long long)ds.size(), (long long)ds.train_size(), ds.held_out().size(),
      ds.paired().size(), ds.image_size(), ds.image_size(), ds.attr_dim());
  return 0;
}

const CommandRegistrar kDataset{
    {"dataset", "generate an environment's multimodal dataset", run_dataset}};

}  // namespace
}  // namespace gwrl::cli
