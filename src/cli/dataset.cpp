// `gwrl dataset`: generates an environment's multimodal dataset (docs/datasets.md).
#include "envs/dataset.h"

#include <cstdio>
#include <string>

#include "cli/command.h"
#include "util/args.h"

namespace gwrl::cli {
namespace {

int run_dataset(const std::vector<std::string>& args) {
  ArgParser p("gwrl dataset", "generate a dataset: images, attributes, states, U_v/U_attr/M");
  p.option("env", "simple-shapes", environment_help())
      .option("size", "", "training items (U_v = U_attr = all of them)", true)
      .option("paired-fraction", "1", "fraction of training items in M: 1 full, 0.01 low")
      .option("held-out", "1000", "extra items outside every training set")
      .option("out-of-view", "0",
              "share of items with the object out of view (Factory); 0 = the paper's")
      .option("seed", "0", "generation seed")
      .option("threads", "1", "worker threads (the data does not depend on it)")
      .option("out", "", "output directory", true)
      .flag("no-progress", "no progress bar");
  if (!p.parse(args)) return 0;
  envs::DatasetSpec spec;
  spec.size = p.get_int("size");
  spec.held_out_size = p.get_int("held-out");
  spec.paired_fraction = p.get_double("paired-fraction");
  spec.out_of_view = p.get_double("out-of-view");
  spec.seed = uint64_t(p.get_int("seed"));
  spec.threads = int(p.get_int("threads"));
  if (spec.size <= 0) throw UsageError("gwrl dataset: --size must be positive");
  if (spec.held_out_size < 0) throw UsageError("gwrl dataset: --held-out must be >= 0");
  if (!(spec.paired_fraction >= 0 && spec.paired_fraction <= 1))
    throw UsageError("gwrl dataset: --paired-fraction must be in [0, 1]");
  if (spec.threads <= 0) throw UsageError("gwrl dataset: --threads must be positive");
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
