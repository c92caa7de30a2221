#include "util/args.h"

#include <gtest/gtest.h>

namespace gwrl {

ArgParser make_parser() {
  ArgParser p("gwrl test", "a test command");
  p.option("steps", "100", "number of steps")
      .option("out", "", "output", true)
      .flag("json", "json");
  return p;
}

TEST(ArgParser, ParsesValuesDefaultsAndSwitches) {
  auto p = make_parser();
  ASSERT_TRUE(p.parse({"--out", "dir", "--json"}));
  EXPECT_EQ(p.get_int("steps"), 100);
  EXPECT_EQ(p.get("out"), "dir");
  EXPECT_TRUE(p.get_flag("json"));
  auto q = make_parser();
  ASSERT_TRUE(q.parse({"--steps=7", "--out=x"}));
  EXPECT_EQ(q.get_int("steps"), 7);
  EXPECT_FALSE(q.get_flag("json"));
}

TEST(ArgParser, RejectsBadInput) {
  EXPECT_THROW(make_parser().parse({"--out", "d", "--nope", "1"}), UsageError);
  EXPECT_THROW(make_parser().parse({"--steps", "3"}), UsageError);  // --out missing
  EXPECT_THROW(make_parser().parse({"--out"}), UsageError);
  EXPECT_THROW(make_parser().parse({"--out", "d", "stray"}), UsageError);
  auto p = make_parser();
  ASSERT_TRUE(p.parse({"--out", "d", "--steps", "ten"}));
  EXPECT_THROW(p.get_int("steps"), UsageError);
}

TEST(ArgParser, HelpListsFlags) {
  const std::string h = make_parser().help();
  EXPECT_NE(h.find("--steps"), std::string::npos);
  EXPECT_NE(h.find("[default: 100]"), std::string::npos);
  EXPECT_NE(h.find("(required)"), std::string::npos);
}

TEST(SplitList, DropsEmptyPiecesAtAnySeparator) {
  using List = std::vector<std::string>;
  EXPECT_EQ(split_list(""), List{});
  EXPECT_EQ(split_list(",,"), List{});
  EXPECT_EQ(split_list("a"), List{"a"});
  EXPECT_EQ(split_list("a,b,,c,"), (List{"a", "b", "c"}));
  EXPECT_EQ(split_list(",a b,c"), (List{"a b", "c"}));
  EXPECT_EQ(split_list("a b  c", ' '), (List{"a", "b", "c"}));
  EXPECT_EQ(split_list("x:1;;y:2", ';'), (List{"x:1", "y:2"}));
}

}  // namespace gwrl
