// The settings tables' one reader: per-environment defaults, JSON-path errors for unknown
// names, wrong types and values out of range, name=value overrides, and the description
// /api/options serves.
#include "util/settings.h"

#include <gtest/gtest.h>

using gwrl::Setting;
using gwrl::SettingError;
using gwrl::SettingTable;
using nlohmann::json;

namespace {

const SettingTable& table() {
  static const SettingTable t(
      "vae", {{"width", Setting::Type::kInt, 4, 4096, 64, {{"factory", 32}}, "channels"},
              {"beta", Setting::Type::kNumber, 0, 100, 0.1, {}, "KL weight"}});
  return t;
}

std::string error_of(const json& j) {
  try {
    table().read(j, "config.vae", table().defaults("factory"));
  } catch (const SettingError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Settings, DefaultsPerEnvironment) {
  EXPECT_EQ(table().defaults("simple-shapes").at("width"), 64);
  EXPECT_EQ(table().defaults("factory").at("width"), 32);
  EXPECT_EQ(table().defaults("factory").at("beta"), 0.1);
}

TEST(Settings, ReadsOverTheBase) {
  const auto v = table().read(json{{"beta", 2}}, "config.vae", table().defaults("factory"));
  EXPECT_EQ(v.at("beta"), 2);
  EXPECT_EQ(v.at("width"), 32);
}

TEST(Settings, ErrorsNameTheJsonPath) {
  EXPECT_EQ(error_of(json{{"widht", 8}}),
            "config.vae.widht: unknown field (expected one of width, beta)");
  EXPECT_EQ(error_of(json{{"width", 3.5}}), "config.vae.width: must be an integer (got 3.5)");
  EXPECT_EQ(error_of(json{{"width", "8"}}), "config.vae.width: must be a number (got \"8\")");
  EXPECT_EQ(error_of(json{{"width", 2}}), "config.vae.width: must be in [4, 4096] (got 2)");
  EXPECT_EQ(error_of(json::array()), "config.vae: must be an object (got [])");
}

TEST(Settings, Overrides) {
  const auto v = table().read_override("width=128", "--set", table().defaults("simple-shapes"));
  EXPECT_EQ(v.at("width"), 128);
  EXPECT_THROW(table().read_override("width", "--set", {}), SettingError);
  EXPECT_THROW(table().read_override("width=wide", "--set", {}), SettingError);
}

TEST(Settings, DescribesEverySetting) {
  const json d = table().describe({"simple-shapes", "factory"});
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0]["name"], "width");
  EXPECT_EQ(d[0]["type"], "int");
  EXPECT_EQ(d[0]["defaults"]["factory"], 32);
  EXPECT_EQ(d[1]["help"], "KL weight");
}

TEST(Settings, RefusesADefaultOutsideItsRange) {
  EXPECT_THROW(SettingTable("x", {{"n", Setting::Type::kInt, 1, 10, 0, {}, ""}}), std::logic_error);
}
