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
#include "envs/dataset_layout.h"

namespace {

using gwrl::envs::DatasetHeader;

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
    DatasetHeader h{};
    std::memcpy(&h, bytes.data(), std::min(bytes.size(), sizeof h));
    std::memcpy(h.magic, gwrl::envs::kDatasetMagic, 8);
    h.version = gwrl::envs::kDatasetVersion;
    h.header_bytes = sizeof(DatasetHeader);
    gwrl::envs::lay_out(h);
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
