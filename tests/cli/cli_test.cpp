// Runs the built gwrl binary as a user would.
#include <gtest/gtest.h>

#include <string>

#include "common/run_binary.h"

namespace {

using gwrl::test::run_gwrl;

TEST(Cli, HelpAndVersion) {
  auto h = run_gwrl("--help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("usage: gwrl"), std::string::npos);
  auto v = run_gwrl("--version");
  EXPECT_EQ(v.code, 0);
  EXPECT_EQ(v.out.rfind("gwrl ", 0), 0u);
}

TEST(Cli, UnknownCommandIsOneLineAndExit2) {
  auto r = run_gwrl("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("unknown command 'frobnicate'"), std::string::npos);
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1);
}

}  // namespace
