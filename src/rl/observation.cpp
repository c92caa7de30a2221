// Representation names and the encoders behind them.
#include "rl/observation.h"

#include <cstring>
#include <stdexcept>

namespace gwrl::rl {
namespace {

const std::vector<std::string>& multimodal_models() {
  static const std::vector<std::string> m{"gw", "gw_nocycle", "clip", "avae"};
  return m;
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

ReprSpec parse_repr(const std::string& name) {
  if (name == "attr") return {name, "", "attr"};
  if (name == "v") return {name, "vae", "v"};
  for (const auto& m : multimodal_models()) {
    if (name == m + "_attr") return {name, m, "attr"};
    if (name == m + "_v") return {name, m, "v"};
  }
  std::string known;
  for (const auto& r : repr_names()) known += (known.empty() ? "" : ", ") + r;
  throw std::invalid_argument("unknown observation representation '" + name + "' (known: " +
                              known + ")");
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

std::unique_ptr<ObservationEncoder> make_observation_encoder(const std::string& repr,
                                                             const envs::Env& env,
                                                             const ModelPaths& models) {
  const ReprSpec spec = parse_repr(repr);
  (void)models;
  if (spec.name == "attr") return std::make_unique<AttrEncoder>(env.attr_dim());
  throw std::runtime_error("observation '" + repr + "' needs the models library, not built yet");
}

}  // namespace gwrl::rl
