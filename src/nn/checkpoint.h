// Versioned binary checkpoints: magic "GWRLCKPT", format version, JSON metadata string,
// named float32 tensors, FNV-1a 64 checksum over the payload. Written atomically (tmp file,
// fsync, rename); loading refuses damaged or mismatched files with a message naming the
// file and the problem.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "nn/module.h"
#include "nn/optim.h"
#include "nn/tensor.h"

namespace gwrl::nn {

inline constexpr uint32_t kCheckpointVersion = 1;

struct Checkpoint {
  std::string metadata;  // free-form, by convention JSON
  std::vector<std::pair<std::string, Tensor>> tensors;

  // nullptr if absent.
  const Tensor* find(const std::string& name) const;
  void add(std::string name, Tensor t) { tensors.emplace_back(std::move(name), std::move(t)); }
};

// Layout (little-endian): "GWRLCKPT" | u32 version | u64 payload bytes | payload | u64
// fnv1a(payload) payload: u64 metadata bytes, metadata | u64 count | per tensor: u32 name bytes,
// name,
//          u32 rank, i64 dims[rank], f32 data[numel]
void save_checkpoint(const std::string& path, const Checkpoint& ckpt);
// Throws std::runtime_error("checkpoint <path>: <what is wrong>").
Checkpoint load_checkpoint(const std::string& path);

uint64_t fnv1a64(const void* data, size_t size, uint64_t hash = 0xcbf29ce484222325ULL);

// A module's parameters and buffers under their dotted names (as a PyTorch state dict) and
// optionally an optimiser's state ("optim." + name).
Checkpoint make_checkpoint(Module& module, Optimizer* optimizer, std::string metadata);
// Copies every tensor the module (and optimiser) expects from ckpt; throws naming `path`
// for a missing tensor or a shape mismatch. Extra tensors in the file are ignored.
void restore_checkpoint(const Checkpoint& ckpt, const std::string& path, Module& module,
                        Optimizer* optimizer);

void save_module(const std::string& path, Module& module, Optimizer* optimizer = nullptr,
                 const std::string& metadata = "{}");
// Returns the metadata string.
std::string load_module(const std::string& path, Module& module, Optimizer* optimizer = nullptr);

}  // namespace gwrl::nn
