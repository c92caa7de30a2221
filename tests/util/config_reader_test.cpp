// A config struct read through its table by ConfigReader: former names renamed, the fields
// the JSON has over the base's, the table's checks and the struct's own rules, in that order.
#include "util/config_reader.h"

#include <gtest/gtest.h>

using gwrl::ConfigReader;
using gwrl::Setting;
using gwrl::SettingError;
using gwrl::SettingTable;
using nlohmann::json;

namespace {

struct Box {
  int width{};
  double lr{};
};

template <class C, class Visit>
void box_fields(C& c, Visit&& visit) {
  visit("width", c.width);
  visit("lr", c.lr);
}

const SettingTable& box_settings() {
  static const SettingTable t("box", {{"width", Setting::Type::kInt, 1, 100, 8, {}, "width"},
                                      {"lr", Setting::Type::kNumber, 0, 1, 0.1, {}, "rate"}});
  return t;
}

json box_json(const Box& b) {
  json j = json::object();
  box_fields(b, gwrl::json_writer(j));
  return j;
}

const ConfigReader<Box> reader = {
    box_settings, box_json, [](const json& v, Box& b) { box_fields(b, gwrl::json_reader(v)); },
    [](const Box& b, const std::string& path) {
      if (b.width % 2) throw SettingError(gwrl::field_path(path, "width"), "must be even");
    },
    [](const json& j) {
      return gwrl::with_current_names(j, {{"learning_rate", "lr"}});
    }};

}  // namespace

TEST(ConfigReader, ReadsOverTheBaseWithFormerNamesAndRules) {
  const Box b = reader.from_json({{"learning_rate", 0.5}}, Box{8, 0.1}, "box");
  EXPECT_EQ(b.width, 8);
  EXPECT_DOUBLE_EQ(b.lr, 0.5);
  try {
    reader.from_json({{"width", 200}}, b, "box");
    FAIL();
  } catch (const SettingError& e) {
    EXPECT_STREQ(e.what(), "box.width: must be in [1, 100] (got 200)");
  }
  try {
    reader.from_json({{"width", 7}}, b, "box");
    FAIL();
  } catch (const SettingError& e) {
    EXPECT_STREQ(e.what(), "box.width: must be even");
  }
  EXPECT_THROW(reader.validate(Box{}, ""), SettingError);  // zeros: width 0 is out of range
  EXPECT_EQ(gwrl::current_name("learning_rate", {{"learning_rate", "lr"}}), "lr");
  EXPECT_EQ(gwrl::current_name("gamma", {{"learning_rate", "lr"}}), "gamma");
  EXPECT_EQ(gwrl::field_path("", "width"), "width");
}
