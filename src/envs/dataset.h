// The multimodal dataset of an environment (images, attribute vectors, raw states) and its
// index sets U_v, U_attr, M = U_v ∩ U_attr (paper, section "Training the GW") plus a
// held-out split, in one memory-mapped binary file; the format is in docs/datasets.md.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "envs/env.h"

namespace gwrl::envs {

inline constexpr uint32_t kDatasetVersion = 1;
inline constexpr const char* kDatasetFile = "data.gwds";      // the binary file in DIR
inline constexpr const char* kDatasetMetaFile = "meta.json";  // a readable copy of the header
inline constexpr const char* kDatasetContactSheet = "contact_sheet.png";

struct DatasetSpec {
  int64_t size = 0;              // training items (U_v = U_attr = all of them)
  int64_t held_out_size = 0;     // extra items kept out of every training set
  double paired_fraction = 1.0;  // |M| = round(F * size); 1 = full regime, 0.01 = low
  uint64_t seed = 0;
  int threads = 1;  // generation workers; the result does not depend on it
  // Beyond the paper: the share of items drawn with the object out of view (item i is one
  // when a draw of its own stream falls below it), for environments whose object can leave
  // the view (EnvSpec::object_can_leave_view). 0 keeps every item as before.
  double out_of_view = 0.0;
};

// Draws spec.size + spec.held_out_size items with env.sample_dataset_item (item i from
// Rng(mix_seed(seed, i)), so any item is reproducible alone) and writes DIR/data.gwds,
// DIR/meta.json and DIR/contact_sheet.png (the first 64 images). Creates DIR if needed.
// `on_progress` (optional) gets the fraction done a few times a second; an exception it
// throws stops the workers and leaves generate_dataset with that exception (how a caller
// cancels; the partial file is left for the caller to remove).
void generate_dataset(const Env& env, const DatasetSpec& spec, const std::string& dir,
                      bool progress, const std::function<void(double)>& on_progress = {});

// The index sets of a dataset, as generate_dataset builds them: U_v = U_attr = 0..size-1,
// M = the first round(F*size) entries of a seeded permutation of 0..size-1 (sorted),
// held-out = size..size+held_out_size-1.
struct DatasetSplits {
  std::vector<int64_t> u_v, u_attr, paired, held_out;
};
DatasetSplits make_dataset_splits(const DatasetSpec& spec);

// A dataset opened read-only through mmap; the pointers stay valid while it lives.
class Dataset {
 public:
  explicit Dataset(const std::string& dir);  // throws std::runtime_error naming the problem

  const std::string& env_name() const { return env_name_; }
  uint32_t version() const { return version_; }
  int64_t size() const { return count_; }  // every stored item, training and held-out
  int64_t train_size() const { return train_size_; }
  int image_size() const { return image_size_; }  // images are [image_size, image_size, 3]
  int attr_dim() const { return attr_dim_; }
  int state_dim() const { return state_dim_; }
  uint64_t seed() const { return seed_; }
  double paired_fraction() const { return paired_fraction_; }
  const std::vector<std::string>& state_names() const { return state_names_; }

  const uint8_t* image(int64_t i) const;  // [H, W, 3] RGB, row 0 at the top
  const float* attr(int64_t i) const;     // [attr_dim], in [-1, 1]
  const float* state(int64_t i) const;    // [state_dim]

  // Batches for training: out[b] holds item items[b]. Images as float32 NCHW in [0, 1]
  // ([B, 3, H, W]), attributes and states as [B, attr_dim] / [B, state_dim].
  void gather_images(std::span<const int64_t> items, float* out) const;
  void gather_attrs(std::span<const int64_t> items, float* out) const;

  std::span<const int64_t> u_v() const { return u_v_; }
  std::span<const int64_t> u_attr() const { return u_attr_; }
  std::span<const int64_t> paired() const { return paired_; }  // M
  std::span<const int64_t> held_out() const { return held_out_; }

 private:
  // Owns the read-only mapping of the file, so Dataset's moves can be memberwise: the
  // pointers and spans below stay valid because a move hands the mapping over intact.
  class Mapping {
   public:
    Mapping() = default;
    Mapping(void* data, size_t bytes) : data_(data), bytes_(bytes) {}
    ~Mapping();
    Mapping(Mapping&& other) noexcept;
    Mapping& operator=(Mapping&& other) noexcept;
    const void* data() const { return data_; }
    size_t bytes() const { return bytes_; }

   private:
    void* data_ = nullptr;
    size_t bytes_ = 0;
  };

  void check_index(int64_t i) const;

  Mapping map_;
  std::string env_name_;
  uint32_t version_ = 0;
  int64_t count_ = 0, train_size_ = 0;
  int image_size_ = 0, attr_dim_ = 0, state_dim_ = 0;
  uint64_t seed_ = 0;
  double paired_fraction_ = 0.0;
  std::vector<std::string> state_names_;
  const uint8_t* images_ = nullptr;  // [count, H, W, 3]
  const float* attrs_ = nullptr;     // [count, attr_dim]
  const float* states_ = nullptr;    // [count, state_dim]
  std::span<const int64_t> u_v_, u_attr_, paired_, held_out_;
};

}  // namespace gwrl::envs
