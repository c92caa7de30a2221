// Section layout of the gwrl dataset file (envs/dataset_layout.h, docs/datasets.md).
#include "envs/dataset_layout.h"

namespace gwrl::envs {
namespace {

uint64_t align_up(uint64_t v) { return (v + kDatasetAlign - 1) / kDatasetAlign * kDatasetAlign; }

}  // namespace

void lay_out(DatasetHeader& h) {
  const uint64_t n = uint64_t(h.count);
  const uint64_t side = uint64_t(h.image_size);
  uint64_t at = align_up(sizeof(DatasetHeader));
  auto place = [&](uint64_t& off, uint64_t bytes) {
    off = at;
    at = align_up(at + bytes);
  };
  place(h.off_images, n * side * side * 3);
  place(h.off_attrs, n * uint64_t(h.attr_dim) * sizeof(float));
  place(h.off_states, n * uint64_t(h.state_dim) * sizeof(float));
  place(h.off_u_v, uint64_t(h.n_u_v) * sizeof(int64_t));
  place(h.off_u_attr, uint64_t(h.n_u_attr) * sizeof(int64_t));
  place(h.off_paired, uint64_t(h.n_paired) * sizeof(int64_t));
  place(h.off_held_out, uint64_t(h.n_held_out) * sizeof(int64_t));
  place(h.off_names, h.bytes_names);
  h.file_bytes = at;
}

}  // namespace gwrl::envs
