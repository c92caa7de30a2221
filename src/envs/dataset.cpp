// Writing and memory-mapping the gwrl dataset file (docs/datasets.md): a 256-byte header,
// then 64-byte aligned sections for images, attributes, states, index sets and state names.
#include "envs/dataset.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <utility>

#include "envs/dataset_layout.h"
#include "util/image.h"
#include "util/progress.h"

namespace gwrl::envs {
namespace {

constexpr uint64_t kPairedStream = 0x50414952ULL;  // "PAIR": the stream that picks M
constexpr uint64_t kHiddenStream = 0x48494445ULL;  // "HIDE": picks the out-of-view items

// Whether item i is drawn with its object out of view (DatasetSpec::out_of_view).
bool item_hides_object(uint64_t seed, int64_t i, double out_of_view) {
  if (out_of_view <= 0) return false;  // no draw: datasets from before the setting stay
  return Rng(mix_seed(mix_seed(seed, kHiddenStream), uint64_t(i))).uniform() < out_of_view;
}

using Header = DatasetHeader;

std::string join_names(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += n + '\0';
  return s;
}

// Fills items [begin, end) of the mapped file, each from its own seeded stream.
void fill_items(const Env& env, uint64_t seed, double out_of_view, uint8_t* base, const Header& h,
                int64_t begin, int64_t end, int64_t stride, std::atomic<int64_t>& done,
                const std::atomic<bool>& stop) {
  const size_t image_bytes = size_t(h.image_size) * h.image_size * 3;
  std::vector<float> state;
  for (int64_t i = begin; i < end && !stop.load(std::memory_order_relaxed); i += stride) {
    Rng rng(mix_seed(seed, uint64_t(i)));
    auto* attr = reinterpret_cast<float*>(base + h.off_attrs) + i * h.attr_dim;
    uint8_t* image = base + h.off_images + i * image_bytes;
    if (item_hides_object(seed, i, out_of_view))
      env.sample_hidden_object_item(rng, attr, image, &state);
    else
      env.sample_dataset_item(rng, attr, image, &state);
    if (int(state.size()) != h.state_dim)
      throw std::logic_error(env.name() + ": sample_dataset_item gave a state of the wrong size");
    std::copy(state.begin(), state.end(),
              reinterpret_cast<float*>(base + h.off_states) + i * h.state_dim);
    done.fetch_add(1, std::memory_order_relaxed);
  }
}

void write_contact_sheet(const uint8_t* images, int64_t count, int size, const std::string& path) {
  std::vector<Image> tiles;
  for (int64_t i = 0; i < std::min<int64_t>(count, 64); ++i) {
    Image tile(size, size);
    std::memcpy(tile.rgb.data(), images + size_t(i) * size * size * 3, tile.rgb.size());
    tiles.push_back(std::move(tile));
  }
  Image sheet = tile_images(tiles, 8, 1);
  write_png(path, size < 64 ? upscale(sheet, 2) : sheet);
}

void write_meta(const Header& h, const std::vector<std::string>& names, const std::string& path) {
  nlohmann::json j = {{"format", "gwrl-dataset"},
                      {"version", h.version},
                      {"env", std::string(h.env)},
                      {"count", h.count},
                      {"train_size", h.train_size},
                      {"held_out_size", h.n_held_out},
                      {"image_size", h.image_size},
                      {"attr_dim", h.attr_dim},
                      {"state_dim", h.state_dim},
                      {"state_names", names},
                      {"seed", h.seed},
                      {"paired_fraction", h.paired_fraction},
                      {"u_v_size", h.n_u_v},
                      {"u_attr_size", h.n_u_attr},
                      {"paired_size", h.n_paired},
                      {"file", kDatasetFile},
                      {"file_bytes", h.file_bytes}};
  std::ofstream out(path);
  out << j.dump(2) << "\n";
  if (!out) throw std::runtime_error("cannot write " + path);
}

[[noreturn]] void fail_errno(const std::string& what, const std::string& path) {
  throw std::runtime_error(what + " " + path + ": " + std::strerror(errno));
}

}  // namespace

DatasetSplits make_dataset_splits(const DatasetSpec& spec) {
  if (spec.size <= 0) throw std::invalid_argument("dataset size must be positive");
  if (spec.held_out_size < 0) throw std::invalid_argument("held-out size must be >= 0");
  if (!(spec.paired_fraction >= 0.0 && spec.paired_fraction <= 1.0))
    throw std::invalid_argument("paired fraction must be in [0, 1]");
  DatasetSplits s;
  s.u_v.resize(size_t(spec.size));
  for (int64_t i = 0; i < spec.size; ++i) s.u_v[size_t(i)] = i;
  s.u_attr = s.u_v;
  const auto n_paired = int64_t(std::llround(spec.paired_fraction * double(spec.size)));
  auto perm = Rng(mix_seed(spec.seed, kPairedStream)).permutation(spec.size);
  s.paired.assign(perm.begin(), perm.begin() + n_paired);
  std::sort(s.paired.begin(), s.paired.end());
  for (int64_t i = 0; i < spec.held_out_size; ++i) s.held_out.push_back(spec.size + i);
  return s;
}

void generate_dataset(const Env& env, const DatasetSpec& spec, const std::string& dir,
                      bool progress, const std::function<void(double)>& on_progress) {
  const DatasetSplits splits = make_dataset_splits(spec);
  const std::vector<std::string> names = env.state_names();
  const std::string name_blob = join_names(names);
  if (env.name().size() >= 32) throw std::invalid_argument("env name too long for the header");
  if (!(spec.out_of_view >= 0 && spec.out_of_view <= 1))
    throw std::invalid_argument("dataset: out_of_view must be in [0, 1]");
  if (spec.out_of_view > 0 && !env.spec().object_can_leave_view)
    throw std::invalid_argument("dataset: out_of_view must be 0: the object of '" + env.name() +
                                "' never leaves the view");

  Header h{};
  std::memcpy(h.magic, kDatasetMagic, sizeof(kDatasetMagic));
  h.version = kDatasetVersion;
  h.header_bytes = sizeof(Header);
  std::memcpy(h.env, env.name().data(), env.name().size());
  h.count = spec.size + spec.held_out_size;
  h.train_size = spec.size;
  h.image_size = env.image_size();
  h.attr_dim = env.attr_dim();
  h.state_dim = int32_t(names.size());
  h.seed = spec.seed;
  h.paired_fraction = spec.paired_fraction;
  h.n_u_v = int64_t(splits.u_v.size());
  h.n_u_attr = int64_t(splits.u_attr.size());
  h.n_paired = int64_t(splits.paired.size());
  h.n_held_out = int64_t(splits.held_out.size());
  h.bytes_names = name_blob.size();
  lay_out(h);

  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + kDatasetFile;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) fail_errno("cannot create", path);
  if (::ftruncate(fd, off_t(h.file_bytes)) != 0) {
    ::close(fd);
    fail_errno("cannot size", path);
  }
  // Reserve the blocks now: a write through the mapping into a full disk is a SIGBUS that
  // kills the process, where this is an error naming the file.
  if (const int err = ::posix_fallocate(fd, 0, off_t(h.file_bytes)); err != 0) {
    ::close(fd);
    errno = err;
    fail_errno("no room for", path);
  }
  void* map = ::mmap(nullptr, h.file_bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) fail_errno("cannot map", path);
  auto* base = static_cast<uint8_t*>(map);

  std::memcpy(base, &h, sizeof(h));
  auto put = [&](uint64_t off, const std::vector<int64_t>& v) {
    std::memcpy(base + off, v.data(), v.size() * sizeof(int64_t));
  };
  put(h.off_u_v, splits.u_v);
  put(h.off_u_attr, splits.u_attr);
  put(h.off_paired, splits.paired);
  put(h.off_held_out, splits.held_out);
  std::memcpy(base + h.off_names, name_blob.data(), name_blob.size());

  // Workers take interleaved items, each with its own clone of the env (sampling may use
  // scratch buffers); item i's content depends on i and the seed only.
  const int threads = std::max(1, spec.threads);
  std::atomic<int64_t> done{0};
  std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
  std::atomic<bool> failed{false};
  std::vector<std::unique_ptr<Env>> clones;
  for (int t = 0; t < threads; ++t) clones.push_back(env.clone());
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t)
    workers.emplace_back([&, t] {
      try {
        fill_items(*clones[size_t(t)], spec.seed, spec.out_of_view, base, h, t, h.count, threads,
                   done, failed);
      } catch (...) {
        errors[size_t(t)] = std::current_exception();
        failed = true;
      }
    });
  std::exception_ptr stopped_by_caller;
  {
    ProgressBar bar("dataset " + env.name(), h.count, progress);
    while (done.load() < h.count && !failed.load()) {
      bar.update(done.load());
      if (on_progress) {
        try {
          on_progress(double(done.load()) / double(std::max<int64_t>(1, h.count)));
        } catch (...) {
          stopped_by_caller = std::current_exception();
          failed = true;
          break;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    for (auto& w : workers) w.join();
    bar.finish();
  }
  if (stopped_by_caller) errors.insert(errors.begin(), stopped_by_caller);
  for (auto& e : errors)
    if (e) {
      ::munmap(map, h.file_bytes);
      std::rethrow_exception(e);
    }

  write_contact_sheet(base + h.off_images, h.count, h.image_size, dir + "/" + kDatasetContactSheet);
  if (::msync(map, h.file_bytes, MS_SYNC) != 0) fail_errno("cannot flush", path);
  ::munmap(map, h.file_bytes);
  write_meta(h, names, dir + "/" + kDatasetMetaFile);
}

Dataset::Dataset(const std::string& dir) {
  const std::string path = dir + "/" + kDatasetFile;
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) fail_errno("cannot open dataset", path);
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    fail_errno("cannot stat", path);
  }
  if (size_t(st.st_size) < sizeof(Header)) {
    ::close(fd);
    throw std::runtime_error(path + " is too short to be a gwrl dataset");
  }
  void* map = ::mmap(nullptr, size_t(st.st_size), PROT_READ, MAP_SHARED, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) fail_errno("cannot map", path);
  map_ = Mapping(map, size_t(st.st_size));
  Header h;
  std::memcpy(&h, map_.data(), sizeof(h));
  // Throwing from the constructor destroys map_, which unmaps the file.
  auto bad = [&](const std::string& why) { throw std::runtime_error(path + ": " + why); };
  if (std::memcmp(h.magic, kDatasetMagic, sizeof(kDatasetMagic)) != 0)
    bad("not a gwrl dataset (bad magic)");
  if (h.version != kDatasetVersion)
    bad("format version " + std::to_string(h.version) + ", this gwrl reads version " +
        std::to_string(kDatasetVersion));
  Header expected = h;
  lay_out(expected);
  if (h.header_bytes != sizeof(Header) || h.count < 0 || h.image_size <= 0 || h.attr_dim <= 0 ||
      h.state_dim < 0 || std::memcmp(&expected, &h, sizeof(h)) != 0)
    bad("inconsistent header");
  if (h.file_bytes != map_.bytes())
    bad("truncated: " + std::to_string(map_.bytes()) + " bytes, header says " +
        std::to_string(h.file_bytes));

  // The layout check above recomputes the offsets with wrapping arithmetic, so a damaged
  // header can agree with it and still point past the file: check every region.
  auto inside = [&](uint64_t off, int64_t n, uint64_t item_bytes) {
    if (off > h.file_bytes || n < 0) return false;
    return item_bytes == 0 || uint64_t(n) <= (h.file_bytes - off) / item_bytes;
  };
  const uint64_t pixels = uint64_t(h.image_size) * uint64_t(h.image_size) * 3;
  if (!inside(h.off_images, h.count, pixels) ||
      !inside(h.off_attrs, h.count, 4 * uint64_t(h.attr_dim)) ||
      !inside(h.off_states, h.count, 4 * uint64_t(h.state_dim)) || !inside(h.off_u_v, h.n_u_v, 8) ||
      !inside(h.off_u_attr, h.n_u_attr, 8) || !inside(h.off_paired, h.n_paired, 8) ||
      !inside(h.off_held_out, h.n_held_out, 8) || h.bytes_names > uint64_t(INT64_MAX) ||
      !inside(h.off_names, int64_t(h.bytes_names), 1))
    bad("inconsistent header (a section lies outside the file)");

  const auto* base = static_cast<const uint8_t*>(map_.data());
  env_name_.assign(h.env, strnlen(h.env, sizeof(h.env)));
  version_ = h.version;
  count_ = h.count;
  train_size_ = h.train_size;
  image_size_ = h.image_size;
  attr_dim_ = h.attr_dim;
  state_dim_ = h.state_dim;
  seed_ = h.seed;
  paired_fraction_ = h.paired_fraction;
  images_ = base + h.off_images;
  attrs_ = reinterpret_cast<const float*>(base + h.off_attrs);
  states_ = reinterpret_cast<const float*>(base + h.off_states);
  auto span_at = [&](uint64_t off, int64_t n) {
    return std::span<const int64_t>(reinterpret_cast<const int64_t*>(base + off), size_t(n));
  };
  u_v_ = span_at(h.off_u_v, h.n_u_v);
  u_attr_ = span_at(h.off_u_attr, h.n_u_attr);
  paired_ = span_at(h.off_paired, h.n_paired);
  held_out_ = span_at(h.off_held_out, h.n_held_out);
  for (auto s : {u_v_, u_attr_, paired_, held_out_})
    for (int64_t i : s)
      if (i < 0 || i >= count_) bad("index set entry " + std::to_string(i) + " out of range");
  const char* names = reinterpret_cast<const char*>(base + h.off_names);
  for (uint64_t at = 0; at < h.bytes_names;) {
    const size_t len = strnlen(names + at, h.bytes_names - at);
    state_names_.emplace_back(names + at, len);
    at += len + 1;
  }
  if (int(state_names_.size()) != state_dim_) bad("state names do not match the state size");
}

Dataset::Mapping::~Mapping() {
  if (data_) ::munmap(data_, bytes_);
}

Dataset::Mapping::Mapping(Mapping&& other) noexcept
    : data_(std::exchange(other.data_, nullptr)), bytes_(std::exchange(other.bytes_, 0)) {}

Dataset::Mapping& Dataset::Mapping::operator=(Mapping&& other) noexcept {
  if (this == &other) return *this;
  if (data_) ::munmap(data_, bytes_);
  data_ = std::exchange(other.data_, nullptr);
  bytes_ = std::exchange(other.bytes_, 0);
  return *this;
}

void Dataset::check_index(int64_t i) const {
  if (i < 0 || i >= count_)
    throw std::out_of_range("dataset item " + std::to_string(i) + " out of range [0, " +
                            std::to_string(count_) + ")");
}

const uint8_t* Dataset::image(int64_t i) const {
  check_index(i);
  return images_ + size_t(i) * image_size_ * image_size_ * 3;
}

const float* Dataset::attr(int64_t i) const {
  check_index(i);
  return attrs_ + size_t(i) * attr_dim_;
}

const float* Dataset::state(int64_t i) const {
  check_index(i);
  return states_ + size_t(i) * state_dim_;
}

void Dataset::gather_images(std::span<const int64_t> items, float* out) const {
  const size_t plane = size_t(image_size_) * image_size_;
  for (size_t b = 0; b < items.size(); ++b) {
    const uint8_t* src = image(items[b]);
    float* dst = out + b * 3 * plane;
    for (size_t p = 0; p < plane; ++p)
      for (size_t c = 0; c < 3; ++c) dst[c * plane + p] = float(src[p * 3 + c]) * (1.0f / 255.0f);
  }
}

void Dataset::gather_attrs(std::span<const int64_t> items, float* out) const {
  for (size_t b = 0; b < items.size(); ++b)
    std::copy_n(attr(items[b]), attr_dim_, out + b * size_t(attr_dim_));
}

}  // namespace gwrl::envs
