// The dashboard's files: embedded at build time (cmake/GwrlEmbed.cmake) and identical to
// web/, served with the right MIME types, nothing outside the web root reachable; plus
// the small pieces (SSE formatting, base64, id checks) the API relies on.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "server/data_url.h"
#include "server/event_hub.h"
#include "server/server_fixture.h"
#include "server/web_assets.h"

namespace gwrl::server::testing {
namespace {

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::filesystem::path web_dir = std::filesystem::path(GWRL_SOURCE_DIR) / "web";

TEST(StaticFiles, EmbeddedAssetsMatchWebDirectory) {
  size_t files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(web_dir)) {
    if (!entry.is_regular_file()) continue;
    ++files;
    const std::string rel = std::filesystem::relative(entry.path(), web_dir).generic_string();
    const auto found = find_static_file("/" + rel, "");
    ASSERT_TRUE(found) << rel << " is not embedded (rebuild?)";
    EXPECT_EQ(found->body, read_file(entry.path())) << rel << " differs from the embedded copy";
  }
  EXPECT_EQ(files, web_assets().size());
  EXPECT_GE(files, 5u);
}

TEST(StaticFiles, ServedWithMimeTypesAndNoTraversal) {
  auto c = shared_server().client();
  auto index = c.Get("/");
  ASSERT_TRUE(index);
  EXPECT_EQ(index->status, 200);
  EXPECT_EQ(index->get_header_value("Content-Type"), "text/html; charset=utf-8");
  EXPECT_EQ(index->body, read_file(web_dir / "index.html"));
  EXPECT_EQ(c.Get("/js/app.js")->get_header_value("Content-Type"),
            "text/javascript; charset=utf-8");
  EXPECT_EQ(c.Get("/style.css")->get_header_value("Content-Type"), "text/css; charset=utf-8");
  for (const char* bad : {"/no-such-file.js", "/../CMakeLists.txt", "/js/../../CMakeLists.txt",
                          "/%2e%2e/CMakeLists.txt", "/js//app.js", "/.hidden"}) {
    auto r = c.Get(bad);
    ASSERT_TRUE(r) << bad;
    EXPECT_EQ(r->status, 404) << bad;
    EXPECT_EQ(r->get_header_value("Content-Type"), "application/json") << bad;
  }
}

TEST(StaticFiles, WebRootServesFromDiskAndStaysInside) {
  const auto root =
      std::filesystem::temp_directory_path() / ("gwrl-webroot-" + std::to_string(::getpid()));
  std::filesystem::create_directories(root / "js");
  std::ofstream(root / "index.html") << "<p>dev copy</p>";
  std::ofstream(root / "js" / "x.js") << "let x = 1;";
  std::ofstream(root.parent_path() / "gwrl-outside-secret.txt") << "secret";
  EXPECT_EQ(find_static_file("/", root.string())->body, "<p>dev copy</p>");
  EXPECT_EQ(find_static_file("/js/x.js", root.string())->mime, "text/javascript; charset=utf-8");
  EXPECT_FALSE(find_static_file("/js", root.string()));  // a directory, not a file
  EXPECT_FALSE(find_static_file("/../gwrl-outside-secret.txt", root.string()));
  EXPECT_FALSE(find_static_file("/js/../../gwrl-outside-secret.txt", root.string()));
  EXPECT_FALSE(find_static_file(std::string("/index.html\0x", 13), root.string()));
  std::filesystem::remove_all(root);
  std::filesystem::remove(root.parent_path() / "gwrl-outside-secret.txt");
}

TEST(ServerPieces, EventFormatAndBacklog) {
  EventHub hub(3);
  for (int i = 0; i < 5; ++i) hub.publish("experiment", "{\"i\":" + std::to_string(i) + "}");
  const auto events = hub.wait_after(0, 0);
  ASSERT_EQ(events.size(), 3u);  // the oldest two fell out of the backlog
  EXPECT_EQ(events[0].id, 3u);
  EXPECT_EQ(EventHub::format(events[0]), "id: 3\nevent: experiment\ndata: {\"i\":2}\n\n");
  EXPECT_EQ(EventHub::format({9, "x", "a\nb"}), "id: 9\nevent: x\ndata: a\ndata: b\n\n");
  EXPECT_TRUE(hub.wait_after(5, 10).empty());
  hub.close();
  EXPECT_TRUE(hub.closed());
}

TEST(ServerPieces, Base64) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64_encode(std::string("\xff\x00\x10", 3)), "/wAQ");
  Image im(2, 2, 200);
  EXPECT_EQ(png_data_url(im).rfind("data:image/png;base64,iVBORw0KGgo", 0), 0u);
}

}  // namespace
}  // namespace gwrl::server::testing
