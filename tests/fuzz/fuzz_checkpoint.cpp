// libFuzzer target: the checkpoint reader on damaged files. The first input byte picks
// whether the checksum and payload length are patched to match (so the fuzzer gets past
// them into the tensor records); either way only a std::runtime_error is acceptable.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "nn/checkpoint.h"

namespace {
// Under TMPDIR: tools/fuzz.sh points it at a directory it removes when the run ends.
std::string temp_path() {
  return (std::filesystem::temp_directory_path() /
          ("gwrl_fuzz_ckpt_" + std::to_string(::getpid()) + ".bin"))
      .string();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  // "GWRLCKPT" | u32 version | u64 payload bytes | payload | u64 fnv1a(payload)
  const size_t head = 8 + 4 + 8;
  if ((data[0] & 1) && bytes.size() >= head + 8) {
    const uint64_t payload = bytes.size() - head - 8;
    std::memcpy(bytes.data() + 12, &payload, 8);
    const uint64_t sum = gwrl::nn::fnv1a64(bytes.data() + head, payload);
    std::memcpy(bytes.data() + head + payload, &sum, 8);
  }
  const std::string path = temp_path();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
  }
  try {
    const auto ckpt = gwrl::nn::load_checkpoint(path);
    for (const auto& [name, t] : ckpt.tensors) (void)name.size(), (void)t.numel();
  } catch (const std::runtime_error&) {
  }
  return 0;
}
