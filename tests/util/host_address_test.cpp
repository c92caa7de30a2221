// numeric_host: numeric addresses pass, localhost becomes 127.0.0.1, other names are kept.
#include "util/host_address.h"

#include <gtest/gtest.h>

namespace gwrl {
namespace {

TEST(HostAddress, NumericAddressesAreKept) {
  EXPECT_EQ(numeric_host("127.0.0.1"), "127.0.0.1");
  EXPECT_EQ(numeric_host("0.0.0.0"), "0.0.0.0");
  EXPECT_EQ(numeric_host("192.168.1.20"), "192.168.1.20");
  EXPECT_EQ(numeric_host("::1"), "::1");
  EXPECT_EQ(numeric_host("::"), "::");
  EXPECT_EQ(numeric_host("fe80::1"), "fe80::1");
}

TEST(HostAddress, LocalhostIsLoopback) {
  EXPECT_EQ(numeric_host("localhost"), "127.0.0.1");
  EXPECT_EQ(numeric_host("LocalHost"), "127.0.0.1");
  EXPECT_EQ(numeric_host("localhost."), "127.0.0.1");
  EXPECT_EQ(numeric_host("dashboard.localhost"), "127.0.0.1");
}

TEST(HostAddress, OtherNamesAreLeftToTheResolver) {
  EXPECT_EQ(numeric_host("example.org"), "example.org");
  EXPECT_EQ(numeric_host("notlocalhost"), "notlocalhost");
  EXPECT_EQ(numeric_host("localhost.example.org"), "localhost.example.org");
  EXPECT_EQ(numeric_host("127.0.0.1.5"), "127.0.0.1.5");
  EXPECT_EQ(numeric_host(""), "");
}

}  // namespace
}  // namespace gwrl
