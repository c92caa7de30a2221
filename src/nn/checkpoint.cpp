// Checkpoint serialisation (see checkpoint.h for the byte layout).
#include "nn/checkpoint.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace gwrl::nn {
namespace {

constexpr char kMagic[8] = {'G', 'W', 'R', 'L', 'C', 'K', 'P', 'T'};

template <class T>
void put(std::string& out, T v) {
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("checkpoint " + path + ": " + what);
}

class Reader {
 public:
  Reader(const std::string& data, size_t begin, size_t end, const std::string& path)
      : data_(data), pos_(begin), end_(end), path_(path) {}
  template <class T>
  T get(const char* what) {
    T v;
    bytes(&v, sizeof(T), what);
    return v;
  }
  void bytes(void* dst, size_t n, const char* what) {
    if (n > end_ - pos_) fail(path_, std::string("truncated while reading ") + what);
    if (n == 0) return;  // an empty tensor's data() may be null, which memcpy must not get
    std::memcpy(dst, data_.data() + pos_, n);
    pos_ += n;
  }
  std::string string(size_t n, const char* what) {
    if (n > end_ - pos_) fail(path_, std::string("truncated while reading ") + what);
    std::string s = data_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  bool done() const { return pos_ == end_; }
  size_t left() const { return end_ - pos_; }

 private:
  const std::string& data_;
  size_t pos_, end_;
  const std::string& path_;
};

void write_file_atomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) fail(path, "cannot create " + tmp + ": " + std::strerror(errno));
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      fail(path, "write failed: " + err);
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const std::string err = std::strerror(errno);
    ::close(fd);
    fail(path, "fsync failed: " + err);
  }
  ::close(fd);
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    fail(path, "rename from " + tmp + " failed: " + std::strerror(errno));
}

}  // namespace

uint64_t fnv1a64(const void* data, size_t size, uint64_t hash) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    hash ^= p[i];
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

const Tensor* Checkpoint::find(const std::string& name) const {
  for (const auto& [n, t] : tensors)
    if (n == name) return &t;
  return nullptr;
}

void save_checkpoint(const std::string& path, const Checkpoint& ckpt) {
  std::string payload;
  put<uint64_t>(payload, ckpt.metadata.size());
  payload += ckpt.metadata;
  put<uint64_t>(payload, ckpt.tensors.size());
  for (const auto& [name, t] : ckpt.tensors) {
    put<uint32_t>(payload, static_cast<uint32_t>(name.size()));
    payload += name;
    put<uint32_t>(payload, static_cast<uint32_t>(t.rank()));
    for (int64_t d : t.shape()) put<int64_t>(payload, d);
    payload.append(reinterpret_cast<const char*>(t.data()),
                   static_cast<size_t>(t.numel()) * sizeof(float));
  }
  std::string file(kMagic, sizeof(kMagic));
  put<uint32_t>(file, kCheckpointVersion);
  put<uint64_t>(file, payload.size());
  file += payload;
  put<uint64_t>(file, fnv1a64(payload.data(), payload.size()));
  write_file_atomically(path, file);
}

Checkpoint load_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open (missing file?)");
  std::ostringstream buf;
  buf << in.rdbuf();
  const std::string data = buf.str();
  const size_t header = sizeof(kMagic) + sizeof(uint32_t) + sizeof(uint64_t);
  if (data.size() < sizeof(kMagic) || std::memcmp(data.data(), kMagic, sizeof(kMagic)) != 0)
    fail(path, "bad magic (not a gwrl checkpoint)");
  if (data.size() < header) fail(path, "truncated header");
  uint32_t version;
  uint64_t payload_size;
  std::memcpy(&version, data.data() + sizeof(kMagic), sizeof(version));
  std::memcpy(&payload_size, data.data() + sizeof(kMagic) + sizeof(version), sizeof(payload_size));
  if (version != kCheckpointVersion)
    fail(path, "unsupported format version " + std::to_string(version) + " (this build reads " +
                   std::to_string(kCheckpointVersion) + ")");
  if (data.size() - header < sizeof(uint64_t) ||
      payload_size > data.size() - header - sizeof(uint64_t))
    fail(path, "truncated (file has " + std::to_string(data.size()) + " bytes, header promises " +
                   std::to_string(header + payload_size + sizeof(uint64_t)) + ")");
  if (data.size() != header + payload_size + sizeof(uint64_t))
    fail(path, "trailing bytes after checksum");
  uint64_t stored;
  std::memcpy(&stored, data.data() + header + payload_size, sizeof(stored));
  if (stored != fnv1a64(data.data() + header, payload_size))
    fail(path, "checksum mismatch (file corrupt)");

  Reader r(data, header, header + payload_size, path);
  Checkpoint ckpt;
  ckpt.metadata = r.string(r.get<uint64_t>("metadata size"), "metadata");
  const uint64_t count = r.get<uint64_t>("tensor count");
  for (uint64_t i = 0; i < count; ++i) {
    std::string name = r.string(r.get<uint32_t>("name size"), "tensor name");
    const uint32_t rank = r.get<uint32_t>("rank");
    if (rank > 16) fail(path, "tensor '" + name + "' has implausible rank " + std::to_string(rank));
    Shape shape(rank);
    // The size the dims claim must be in the file before anything is allocated for it
    // (a damaged header once asked for a terabyte; found by tests/fuzz/fuzz_checkpoint).
    uint64_t numel = 1;
    for (auto& d : shape) {
      d = r.get<int64_t>("dims");
      if (d < 0) fail(path, "tensor '" + name + "' has a negative dimension");
      if (d > 0 && numel > r.left() / sizeof(float) / uint64_t(d))
        fail(path, "tensor '" + name + "' is larger than the file");
      numel *= uint64_t(d);
    }
    Tensor t(shape);
    r.bytes(t.data(), static_cast<size_t>(t.numel()) * sizeof(float), "tensor data");
    ckpt.tensors.emplace_back(std::move(name), std::move(t));
  }
  if (!r.done()) fail(path, "unexpected bytes after the last tensor");
  return ckpt;
}

Checkpoint make_checkpoint(Module& module, Optimizer* optimizer, std::string metadata) {
  Checkpoint ckpt;
  ckpt.metadata = std::move(metadata);
  for (auto& [name, p] : module.named_parameters()) ckpt.add(name, p->value());
  for (auto& [name, b] : module.named_buffers()) ckpt.add(name, *b);
  if (optimizer)
    for (auto& [name, s] : optimizer->state()) ckpt.add("optim." + name, *s);
  return ckpt;
}

namespace {
void restore_one(const Checkpoint& ckpt, const std::string& path, const std::string& key,
                 Tensor& dst) {
  const Tensor* src = ckpt.find(key);
  if (!src) fail(path, "missing tensor '" + key + "'");
  if (src->shape() != dst.shape())
    fail(path, "tensor '" + key + "' has shape " + src->shape_string() + ", model expects " +
                   dst.shape_string());
  dst = *src;
}
}  // namespace

void restore_checkpoint(const Checkpoint& ckpt, const std::string& path, Module& module,
                        Optimizer* optimizer) {
  // Check everything before touching anything, so a failed load leaves the model intact.
  auto params = module.named_parameters();
  auto buffers = module.named_buffers();
  BufferList state = optimizer ? optimizer->state() : BufferList{};
  auto check = [&](const std::string& key, const Tensor& dst) {
    const Tensor* src = ckpt.find(key);
    if (!src) fail(path, "missing tensor '" + key + "'");
    if (src->shape() != dst.shape())
      fail(path, "tensor '" + key + "' has shape " + src->shape_string() + ", model expects " +
                     dst.shape_string());
  };
  for (auto& [name, p] : params) check(name, p->value());
  for (auto& [name, b] : buffers) check(name, *b);
  for (auto& [name, s] : state) check("optim." + name, *s);
  for (auto& [name, p] : params) restore_one(ckpt, path, name, p->mutable_value());
  for (auto& [name, b] : buffers) restore_one(ckpt, path, name, *b);
  for (auto& [name, s] : state) restore_one(ckpt, path, "optim." + name, *s);
}

void save_module(const std::string& path, Module& module, Optimizer* optimizer,
                 const std::string& metadata) {
  save_checkpoint(path, make_checkpoint(module, optimizer, metadata));
}

std::string load_module(const std::string& path, Module& module, Optimizer* optimizer) {
  const Checkpoint ckpt = load_checkpoint(path);
  restore_checkpoint(ckpt, path, module, optimizer);
  return ckpt.metadata;
}

}  // namespace gwrl::nn
