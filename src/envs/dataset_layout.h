// The gwrl dataset file's 256-byte header and where its sections lie (docs/datasets.md):
// one declaration for the writer and reader (envs/dataset.cpp) and for the fuzz target that
// builds self-consistent damaged files (tests/fuzz/fuzz_dataset.cpp).
#pragma once

#include <cstdint>

namespace gwrl::envs {

inline constexpr char kDatasetMagic[8] = {'G', 'W', 'R', 'L', 'D', 'A', 'T', 'A'};
inline constexpr uint64_t kDatasetAlign = 64;  // every section starts on a 64-byte boundary

// Little-endian on disk (x86-64 and every target gwrl builds for).
struct DatasetHeader {
  char magic[8];
  uint32_t version;
  uint32_t header_bytes;
  char env[32];  // NUL-padded
  int64_t count;
  int64_t train_size;
  int32_t image_size, attr_dim, state_dim, reserved0;
  uint64_t seed;
  double paired_fraction;
  int64_t n_u_v, n_u_attr, n_paired, n_held_out;
  uint64_t off_images, off_attrs, off_states;
  uint64_t off_u_v, off_u_attr, off_paired, off_held_out;
  uint64_t off_names, bytes_names;  // state names, each NUL-terminated
  uint64_t file_bytes;
  uint8_t reserved[256 - 208];
};
static_assert(sizeof(DatasetHeader) == 256, "the dataset header is 256 bytes");

// Offsets of every section for the header's counts (the off_* fields and file_bytes). Sizes
// are computed in uint64_t, so counts from a damaged header wrap instead of overflowing.
void lay_out(DatasetHeader& h);

}  // namespace gwrl::envs
