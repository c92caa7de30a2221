// Pins the stage DAG of every preset: each stage's key and hash (the sha256 of its kind,
// code version, settings and inputs), against tests/golden/stages/<preset>.json. A change
// that moves any hash reruns every cached stage downstream of it, so it must be deliberate:
// regenerate with GWRL_UPDATE_GOLDEN=1 build/tests/test_experiment and say why in the commit.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "experiment/config.h"
#include "experiment/presets.h"
#include "experiment/stages.h"

using namespace gwrl::experiment;
using nlohmann::json;

namespace {

json stage_hashes(const std::string& preset) {
  json out = json::object();
  for (const auto& s : expand_stages(parse_config(preset_config(preset)))) out[s.key] = s.hash;
  return out;
}

std::string golden_path(const std::string& preset) {
  return std::string(GWRL_SOURCE_DIR) + "/tests/golden/stages/" + preset + ".json";
}

}  // namespace

TEST(PresetHashes, EveryPresetStageHashIsPinned) {
  const bool update = std::getenv("GWRL_UPDATE_GOLDEN") != nullptr;
  for (const auto& preset : preset_names()) {
    SCOPED_TRACE(preset);
    const json actual = stage_hashes(preset);
    if (update) {
      std::ofstream(golden_path(preset)) << actual.dump(1) << "\n";
      continue;
    }
    std::ifstream in(golden_path(preset));
    ASSERT_TRUE(in) << "missing " << golden_path(preset);
    const json expected = json::parse(in);
    for (const auto& [key, hash] : expected.items())
      EXPECT_EQ(actual.value(key, std::string("(missing)")), hash) << key;
    for (const auto& [key, hash] : actual.items())
      EXPECT_TRUE(expected.contains(key)) << "new stage " << key;
  }
}
