// libFuzzer target: the experiment config parser (parse_config_json, parse_config) and the stage
// expansion of every config it accepts. Anything but a ConfigError is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "experiment/config.h"
#include "experiment/stages.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto config = gwrl::experiment::parse_config(gwrl::experiment::parse_config_json(text));
    // An accepted config must round-trip and expand without surprises.
    const auto again =
        gwrl::experiment::parse_config(gwrl::experiment::parse_config_json(config.canonical()));
    if (again.canonical() != config.canonical()) __builtin_trap();
    const auto stages = gwrl::experiment::expand_stages(config);
    if (stages.size() > 100000) __builtin_trap();
  } catch (const gwrl::experiment::ConfigError&) {
  }
  return 0;
}
