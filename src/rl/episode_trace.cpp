// EpisodeTrace: CSV rows of evaluated steps, with the other modality's code beside the one
// the policy read (rl/episode_trace.h).
#include "rl/episode_trace.h"

#include <stdexcept>

namespace gwrl::rl {

EpisodeTrace::EpisodeTrace(std::ostream& out, const envs::Env& env, const ActorCriticPolicy& policy,
                           ObservationEncoder* other, std::string label)
    : out_(out), env_(env.clone()), policy_(policy), other_(other), label_(std::move(label)) {
  if (other_ && other_->dim() != policy_.obs_dim())
    throw std::invalid_argument("episode trace: the other modality's code has " +
                                std::to_string(other_->dim()) + " features, the policy reads " +
                                std::to_string(policy_.obs_dim()));
  out_.precision(7);
}

void EpisodeTrace::write_header() {
  out_ << "policy,episode,step";
  for (const auto& n : env_->state_names()) out_ << ',' << n;
  out_ << ",object_visible";
  for (int k = 0; k < policy_.action_dim(); ++k) out_ << ",action_" << k;
  out_ << ",reward,terminated,truncated";
  for (int k = 0; k < policy_.obs_dim(); ++k) out_ << ",read_" << k;
  for (int k = 0; k < policy_.action_dim(); ++k) out_ << ",mean_action_read_" << k;
  if (other_) {
    for (int k = 0; k < policy_.obs_dim(); ++k) out_ << ",other_" << k;
    for (int k = 0; k < policy_.action_dim(); ++k) out_ << ",mean_action_other_" << k;
  }
  out_ << '\n';
}

void EpisodeTrace::write_mean_action(const float* features) {
  policy_.forward(features, 1, ws_);
  std::vector<float> action(size_t(policy_.action_dim()));
  policy_.select_action(ws_, 0, true, unused_, action.data());
  for (float a : action) out_ << ',' << a;
}

void EpisodeTrace::record(const StepRecord& r) {
  if (r.features.size() != size_t(policy_.obs_dim()))
    throw std::invalid_argument("episode trace: a step without the policy's features");
  out_ << label_ << ',' << r.episode << ',' << r.step;
  for (float v : r.state) out_ << ',' << v;
  out_ << ',' << (env_->object_visible(r.state) ? 1 : 0);
  for (float a : r.action) out_ << ',' << a;
  out_ << ',' << r.reward << ',' << int(r.terminated) << ',' << int(r.truncated);
  for (float v : r.features) out_ << ',' << v;
  write_mean_action(r.features.data());
  if (other_) {
    other_features_.resize(size_t(other_->dim()));
    other_->encode(&r.obs, 1, other_features_.data());
    for (float v : other_features_) out_ << ',' << v;
    write_mean_action(other_features_.data());
  }
  out_ << '\n';
}

}  // namespace gwrl::rl
