// libFuzzer target: opening a damaged dataset file (envs/dataset.h) and reading every
// item it claims to hold. With the first byte odd, the header is made self-consistent
// (magic, version, section offsets and file size recomputed for the counts the fuzzer
// chose), so inputs get past the layout check into the index sets and state names.
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "envs/dataset.h"

namespace {

// The v1 header (envs/dataset.cpp): 256 bytes, sections 64-byte aligned after it.
struct Header {
  char magic[8];
  uint32_t version, header_bytes;
  char env[32];
  int64_t count, train_size;
  int32_t image_size, attr_dim, state_dim, reserved0;
  uint64_t seed;
  double paired_fraction;
  int64_t n_u_v, n_u_attr, n_paired, n_held_out;
  uint64_t off_images, off_attrs, off_states;
  uint64_t off_u_v, off_u_attr, off_paired, off_held_out;
  uint64_t off_names, bytes_names;
  uint64_t file_bytes;
  uint8_t reserved[256 - 208];
};
static_assert(sizeof(Header) == 256);

uint64_t align_up(uint64_t v) { return (v + 63) / 64 * 64; }

void lay_out(Header& h) {
  const uint64_t n = uint64_t(h.count);
  uint64_t at = align_up(sizeof(Header));
  auto place = [&](uint64_t& off, uint64_t bytes) {
    off = at;
    at = align_up(at + bytes);
  };
  place(h.off_images, n * uint64_t(h.image_size) * uint64_t(h.image_size) * 3);
  place(h.off_attrs, n * uint64_t(h.attr_dim) * 4);
  place(h.off_states, n * uint64_t(h.state_dim) * 4);
  place(h.off_u_v, uint64_t(h.n_u_v) * 8);
  place(h.off_u_attr, uint64_t(h.n_u_attr) * 8);
  place(h.off_paired, uint64_t(h.n_paired) * 8);
  place(h.off_held_out, uint64_t(h.n_held_out) * 8);
  place(h.off_names, h.bytes_names);
  h.file_bytes = at;
}

const std::filesystem::path& dir() {
  static const std::filesystem::path d = [] {
    auto p =
        std::filesystem::temp_directory_path() / ("gwrl_fuzz_ds_" + std::to_string(::getpid()));
    std::filesystem::create_directories(p);
    return p;
  }();
  return d;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  if (data[0] & 1) {
    Header h{};
    std::memcpy(&h, bytes.data(), std::min(bytes.size(), sizeof h));
    std::memcpy(h.magic, "GWRLDATA", 8);
    h.version = 1;
    h.header_bytes = sizeof(Header);
    lay_out(h);
    if (h.file_bytes > (4u << 20)) return 0;  // the reader would refuse it as truncated
    std::string rest = bytes.size() > sizeof h ? bytes.substr(sizeof h) : std::string(1, '\0');
    std::string file(reinterpret_cast<const char*>(&h), sizeof h);
    while (file.size() < h.file_bytes) file += rest.substr(0, h.file_bytes - file.size());
    bytes = file.substr(0, h.file_bytes);
  }
  {
    std::ofstream out(dir() / gwrl::envs::kDatasetFile, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
  }
  try {
    gwrl::envs::Dataset ds(dir().string());
    std::vector<int64_t> items;
    // Only a header whose sizes wrapped around could claim more than the file holds.
    const uint64_t per_item = uint64_t(ds.image_size()) * uint64_t(ds.image_size()) * 3;
    if (ds.size() > 0 && per_item > (64u << 20)) __builtin_trap();
    for (int64_t i = 0; i < ds.size() && i < 4; ++i) items.push_back(i);
    std::vector<float> images(items.size() * 3 * size_t(ds.image_size()) * ds.image_size());
    std::vector<float> attrs(items.size() * size_t(ds.attr_dim()));
    ds.gather_images(items, images.data());
    ds.gather_attrs(items, attrs.data());
    std::vector<float> states(items.size() * size_t(ds.state_dim()));
    for (size_t b = 0; b < items.size(); ++b)
      std::copy_n(ds.state(items[b]), ds.state_dim(), states.data() + b * size_t(ds.state_dim()));
    for (auto s : {ds.u_v(), ds.u_attr(), ds.paired(), ds.held_out()})
      for (int64_t i : s) (void)ds.attr(i);
  } catch (const std::runtime_error&) {
  } catch (const std::out_of_range&) {
  }
  return 0;
}
