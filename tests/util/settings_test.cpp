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

namespace {

const SettingTable& inner() {
  static const SettingTable t("coefficients",
                              {{"cycle", Setting::Type::kNumber, 0, 10, 1, {}, ""}});
  return t;
}

// One setting of every other type.
const SettingTable& typed() {
  static const SettingTable t(
      "rl", {Setting::choice("optimizer", {"adam", "rmsprop"}, "adam", "optimiser"),
             Setting::boolean("ortho_init", true, "orthogonal init"),
             Setting::int_list("pi_hidden", 1, 4096, {64, 64}, "layer sizes"),
             Setting::nested("coefficients", inner(), "loss weights"),
             {"gamma", Setting::Type::kNumber, 0, 1, 0.99, {}, "discount"}});
  return t;
}

std::string typed_error(const json& j) {
  try {
    typed().read_json(j, "rl config", typed().defaults_json(""));
  } catch (const SettingError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Settings, EveryTypeHasADefault) {
  const json d = typed().defaults_json("simple-shapes");
  EXPECT_EQ(d["optimizer"], "adam");
  EXPECT_EQ(d["ortho_init"], true);
  EXPECT_EQ(d["pi_hidden"], json({64, 64}));
  EXPECT_EQ(d["coefficients"], json({{"cycle", 1}}));
  EXPECT_EQ(d["gamma"], 0.99);
}

TEST(Settings, EveryTypeIsCheckedWithItsPath) {
  EXPECT_EQ(typed_error({{"optimizer", "sgd"}}),
            "rl config.optimizer: must be one of adam, rmsprop (got \"sgd\")");
  EXPECT_EQ(typed_error({{"optimizer", 1}}),
            "rl config.optimizer: must be one of adam, rmsprop (got 1)");
  EXPECT_EQ(typed_error({{"ortho_init", 1}}),
            "rl config.ortho_init: must be true or false (got 1)");
  EXPECT_EQ(typed_error({{"pi_hidden", {64, 0}}}),
            "rl config.pi_hidden[1]: must be in [1, 4096] (got 0)");
  EXPECT_EQ(typed_error({{"pi_hidden", 64}}),
            "rl config.pi_hidden: must be a non-empty list of integers (got 64)");
  EXPECT_EQ(typed_error({{"coefficients", {{"cycel", 1}}}}),
            "rl config.coefficients.cycel: unknown field (expected one of cycle)");
  EXPECT_EQ(typed_error({{"coefficients", {{"cycle", 11}}}}),
            "rl config.coefficients.cycle: must be in [0, 10] (got 11)");
  EXPECT_EQ(typed_error({{"ortho_init", false}, {"pi_hidden", {8}}}), "");
}

TEST(Settings, TypedOverridesReadTheCommandLineForm) {
  json v = typed().defaults_json("");
  v = typed().read_override_json("optimizer=rmsprop", "--set", v);
  v = typed().read_override_json("ortho_init=false", "--set", v);
  v = typed().read_override_json("pi_hidden=32,16", "--set", v);
  v = typed().read_override_json("gamma=0.5", "--set", v);
  EXPECT_EQ(v["optimizer"], "rmsprop");
  EXPECT_EQ(v["ortho_init"], false);
  EXPECT_EQ(v["pi_hidden"], json({32, 16}));
  EXPECT_EQ(v["gamma"], 0.5);
  EXPECT_EQ(v["coefficients"]["cycle"], 1);  // a nested table keeps what is not given
  EXPECT_THROW(typed().read_override_json("pi_hidden=32,x", "--set", v), SettingError);
}

TEST(Settings, DescribesChoicesAndNestedTables) {
  const json d = typed().describe({"simple-shapes"});
  EXPECT_EQ(d[0]["type"], "choice");
  EXPECT_EQ(d[0]["choices"], json({"adam", "rmsprop"}));
  EXPECT_EQ(d[1]["type"], "bool");
  EXPECT_EQ(d[1]["default"], true);
  EXPECT_EQ(d[2]["type"], "int_list");
  EXPECT_EQ(d[3]["type"], "table");
  EXPECT_EQ(d[3]["settings"][0]["name"], "cycle");
}

// A stage's table is a selection of a trainer's, with the stage's own defaults.
TEST(Settings, SelectsSettingsWithOtherDefaults) {
  const SettingTable s = typed().select("stage", {"gamma", "optimizer"}, {{"gamma", 0.9}});
  EXPECT_EQ(s.names(), (std::vector<std::string>{"gamma", "optimizer"}));
  EXPECT_EQ(s.defaults_json("")["gamma"], 0.9);
  EXPECT_THROW(typed().select("stage", {"lr"}), std::logic_error);
  EXPECT_THROW(typed().defaults(""), std::logic_error);  // numbers only
}

// A setting added later stays out of what a stage hashes while it holds its default (for
// that environment), and is hashed once it differs; the others are always hashed.
TEST(Settings, HashedJsonLeavesOutLaterSettingsAtTheirDefault) {
  const SettingTable t(
      "stage",
      {{"width", Setting::Type::kInt, 1, 64, 8, {}, "width"},
       Setting{"weight", Setting::Type::kNumber, 1, 10, 1, {{"big", 2}}, "weight"}.added_later()});
  EXPECT_EQ(t.hashed_json(t.defaults_json(""), ""), (json{{"width", 8}}));
  EXPECT_EQ(t.hashed_json(json{{"width", 8}, {"weight", 1.0}}, ""), (json{{"width", 8}}));
  EXPECT_EQ(t.hashed_json(json{{"width", 8}, {"weight", 3}}, ""),
            (json{{"width", 8}, {"weight", 3}}));
  EXPECT_EQ(t.hashed_json(json{{"width", 8}, {"weight", 1}}, "big"),
            (json{{"width", 8}, {"weight", 1}}));
  EXPECT_EQ(t.hashed_json(t.defaults_json("big"), "big"), (json{{"width", 8}}));
}

namespace {

std::string error_of(const SettingTable& t, const json& j) {
  try {
    t.read_json(j, "c", t.defaults_json(""));
  } catch (const SettingError& e) {
    return e.what();
  }
  return "";
}

const SettingTable& text_table() {
  static const SettingTable t(
      "text", {Setting::string("mem", "", "\\d+[KMGT]?", "a memory size (e.g. 8G)", "memory"),
               Setting::string("name", "x", "", "", "any text"),
               Setting::string_list("args", {}, "-.*", "an option like --x", "options"),
               Setting::choice_list("regimes", {"full", "low"}, {"full", "low"}, "data regimes")});
  return t;
}

}  // namespace

// Strings match their pattern (an empty default means "not set", so "" is taken); string
// lists check each item; choice lists take distinct choices, at least one.
TEST(Settings, StringsAndListsOfStringsOrChoices) {
  const SettingTable& t = text_table();
  EXPECT_EQ(t.defaults_json("")["regimes"], json({"full", "low"}));
  EXPECT_EQ(error_of(t, {{"mem", "8G"}, {"name", "any thing"}, {"args", {"-a", "--b=1"}}}), "");
  EXPECT_EQ(error_of(t, {{"mem", ""}}), "");
  EXPECT_EQ(error_of(t, {{"mem", "lots"}}), "c.mem: 'lots' is not a memory size (e.g. 8G)");
  EXPECT_EQ(error_of(t, {{"mem", 8}}), "c.mem: must be a string (got 8)");
  EXPECT_EQ(error_of(t, {{"args", {"-a", "b"}}}), "c.args[1]: 'b' is not an option like --x");
  EXPECT_EQ(error_of(t, {{"regimes", {"low"}}}), "");
  EXPECT_EQ(error_of(t, {{"regimes", {"low", "mid"}}}),
            "c.regimes[1]: must be one of full, low (got \"mid\")");
  EXPECT_EQ(error_of(t, {{"regimes", {"low", "low"}}}), "c.regimes[1]: \"low\" is listed twice");
  EXPECT_EQ(error_of(t, {{"regimes", json::array()}}),
            "c.regimes: must be a non-empty list of full, low (got [])");
  // The command-line forms: a string list apart by spaces, a choice list by commas.
  json v = t.read_override_json("args=--qos=x --exclusive", "--set", t.defaults_json(""));
  EXPECT_EQ(v["args"], json({"--qos=x", "--exclusive"}));
  v = t.read_override_json("regimes=low", "--set", v);
  EXPECT_EQ(v["regimes"], json({"low"}));
  const json d = t.describe({});
  EXPECT_EQ(d[0]["type"], "string");
  EXPECT_EQ(d[0]["pattern_help"], "a memory size (e.g. 8G)");
  EXPECT_EQ(d[3]["type"], "choice_list");
  EXPECT_EQ(d[3]["choices"], json({"full", "low"}));
  EXPECT_THROW(SettingTable("bad", {Setting::string("m", "x", "\\d+", "digits", "")}),
               std::logic_error);
}

// Lists of numbers, lists that refuse a repeat, and a setting that also takes a value of
// another kind (a count or a list of seeds).
TEST(Settings, NumberListsDistinctValuesAndAlternatives) {
  const SettingTable t(
      "c", {Setting::number_list("grid", 0, 1, {0.1, 0.5}, "probabilities").distinct_values(),
            Setting{"seeds", Setting::Type::kInt, 1, 10, 2, {}, "a count"}.or_else(
                Setting::int_list("seeds", 0, 100, {0}, "seeds").distinct_values())});
  EXPECT_EQ(t.defaults_json("")["grid"], json({0.1, 0.5}));
  EXPECT_EQ(error_of(t, {{"grid", {0.2, 1}}, {"seeds", 3}}), "");
  EXPECT_EQ(error_of(t, {{"grid", {0.2, 1.5}}}), "c.grid[1]: must be in [0, 1] (got 1.5)");
  EXPECT_EQ(error_of(t, {{"grid", {0.2, 0.2}}}), "c.grid[1]: 0.2 is listed twice");
  EXPECT_EQ(error_of(t, {{"grid", json::array()}}),
            "c.grid: must be a non-empty list of numbers (got [])");
  EXPECT_EQ(error_of(t, {{"seeds", {4, 7}}}), "");
  EXPECT_EQ(error_of(t, {{"seeds", 11}}), "c.seeds: must be in [1, 10] (got 11)");
  EXPECT_EQ(error_of(t, {{"seeds", {4, 4}}}), "c.seeds[1]: 4 is listed twice");
  EXPECT_EQ(error_of(t, {{"seeds", "two"}}), "c.seeds: must be a number or a list (got \"two\")");
  EXPECT_EQ(t.read_override_json("grid=0.3,0.4", "--set", t.defaults_json(""))["grid"],
            json({0.3, 0.4}));
  const json d = t.describe({});
  EXPECT_EQ(d[0]["type"], "number_list");
  EXPECT_EQ(d[0]["distinct"], true);
  EXPECT_EQ(d[1]["or"]["type"], "int_list");
  EXPECT_EQ(d[1]["or"]["max"], 100);
}
