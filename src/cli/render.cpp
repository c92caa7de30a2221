// `gwrl render`: draws random dataset states of an environment as PNGs, with a
// states.json listing each one's raw state and attribute vector.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/command.h"
#include "envs/env.h"
#include "util/args.h"
#include "util/image.h"

namespace gwrl::cli {
namespace {

int run_render(const std::vector<std::string>& args) {
  ArgParser p("gwrl render", "render random states of an environment to PNG files");
  p.option("env", "simple-shapes", environment_help())
      .option("seed", "0", "seed; state k is drawn as dataset item k of this seed")
      .option("count", "16", "number of images")
      .option("scale", "1", "integer upscaling of the written PNGs (nearest neighbour)")
      .option("out", "", "output directory", true);
  if (!p.parse(args)) return 0;
  const int64_t count = p.get_int("count");
  const int64_t scale = p.get_int("scale");
  if (count <= 0) throw UsageError("gwrl render: --count must be positive");
  if (scale < 1 || scale > 64) throw UsageError("gwrl render: --scale must be 1..64");
  auto env = envs::make_env(p.get("env"));
  const auto seed = uint64_t(p.get_int("seed"));
  const std::string out = p.get("out");
  std::filesystem::create_directories(out);
  const std::vector<std::string> names = env->state_names();
  nlohmann::json listing = nlohmann::json::array();
  std::vector<float> attr(size_t(env->attr_dim())), state;
  for (int64_t k = 0; k < count; ++k) {
    Image img(env->image_size(), env->image_size());
    Rng rng(mix_seed(seed, uint64_t(k)));  // the same draw as dataset item k
    env->sample_dataset_item(rng, attr.data(), img.rgb.data(), &state);
    char file[32];
    std::snprintf(file, sizeof(file), "%04lld.png", (long long)k);
    write_png(out + "/" + file, scale > 1 ? upscale(img, int(scale)) : img);
    nlohmann::json st = nlohmann::json::object();
    for (size_t i = 0; i < names.size(); ++i) st[names[i]] = state[i];
    listing.push_back({{"file", file}, {"state", st}, {"attr", attr}});
  }
  nlohmann::json doc = {{"env", env->name()},
                        {"seed", seed},
                        {"image_size", env->image_size()},
                        {"scale", scale},
                        {"states", listing}};
  std::ofstream f(out + "/states.json");
  f << doc.dump(1) << "\n";
  if (!f) throw std::runtime_error("cannot write " + out + "/states.json");
  std::printf("wrote %lld images and states.json to %s\n", (long long)count, out.c_str());
  return 0;
}

const CommandRegistrar kRender{{"render", "render random states of an environment", run_render}};

}  // namespace
}  // namespace gwrl::cli
