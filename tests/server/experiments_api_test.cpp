// API tests of /api/experiments and friends against the real backend: the happy path of
// a tiny experiment, and every kind of bad request (malformed JSON, unknown field,
// out-of-range value, unknown id), each of which must get a 4xx JSON error, change
// nothing and leave the server serving.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <sstream>
#include <thread>

#include "server/server_fixture.h"

namespace gwrl::server::testing {
namespace {

json experiment_list(httplib::Client& c) { return parse(c.Get("/api/experiments"))["experiments"]; }

TEST(ExperimentsApi, HealthAndOptions) {
  auto c = shared_server().client();
  const json health = parse(c.Get("/api/health"));
  EXPECT_TRUE(health["ok"].get<bool>());
  const json options = parse(c.Get("/api/options"));
  ASSERT_TRUE(options["presets"].is_array());
  std::vector<std::string> presets;
  for (const auto& p : options["presets"]) presets.push_back(p["name"]);
  for (const char* want : {"quick", "standard", "paper"})
    EXPECT_NE(std::find(presets.begin(), presets.end(), want), presets.end()) << want;
  for (const char* key : {"environments", "representations", "choices", "numbers"})
    EXPECT_TRUE(options[key].is_array() && !options[key].empty()) << key;
  // Every form field the launch page builds has a value in each preset's config.
  for (const auto& preset : options["presets"])
    for (const auto& number : options["numbers"]) {
      json v = preset["config"];
      std::stringstream path(number["key"].get<std::string>());
      std::string part;
      while (std::getline(path, part, '.'))
        v = v.is_object() && v.contains(part) ? v[part] : json();
      EXPECT_TRUE(v.is_number_integer()) << preset["name"] << " lacks " << number["key"];
    }
}

TEST(ExperimentsApi, CreateListGetStagesCancelDelete) {
  auto c = shared_server().client();
  auto created =
      c.Post("/api/experiments", tiny_experiment_request("lifecycle").dump(), "application/json");
  ASSERT_TRUE(created);
  ASSERT_EQ(created->status, 201) << created->body;
  const json e = json::parse(created->body);
  const std::string id = e["id"];
  EXPECT_EQ(e["name"], "lifecycle");
  for (const char* key : {"status", "progress", "created_at", "preset"})
    EXPECT_TRUE(e.contains(key)) << key;

  bool listed = false;
  for (const auto& x : experiment_list(c)) listed |= x["id"] == id;
  EXPECT_TRUE(listed);
  EXPECT_EQ(parse(c.Get("/api/experiments/" + id))["id"], id);

  const json stages = parse(c.Get("/api/experiments/" + id + "/stages"))["stages"];
  ASSERT_FALSE(stages.empty());
  std::set<std::string> ids;
  for (const auto& s : stages) ids.insert(s["id"].get<std::string>());
  for (const auto& s : stages) {
    for (const char* key : {"id", "status", "progress", "deps"})
      EXPECT_TRUE(s.contains(key)) << key;
    for (const auto& d : s["deps"])
      EXPECT_TRUE(ids.count(d.get<std::string>())) << "dangling dep " << d;
  }

  // Cancel: 200 and the experiment ends "cancelled", or 409 if it had already ended
  // (the stages of a tiny experiment can all finish or fail within milliseconds).
  auto cancelled = c.Post("/api/experiments/" + id + "/cancel", "", "application/json");
  ASSERT_TRUE(cancelled);
  ASSERT_TRUE(cancelled->status == 200 || cancelled->status == 409) << cancelled->body;
  std::string status;
  for (int i = 0; i < 300; ++i) {
    status = parse(c.Get("/api/experiments/" + id))["status"];
    if (status != "pending" && status != "running") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (cancelled->status == 200) {
    EXPECT_EQ(status, "cancelled");
  } else {
    EXPECT_TRUE(status == "done" || status == "failed") << status;
  }

  auto removed = c.Delete("/api/experiments/" + id, "", "application/json");
  ASSERT_TRUE(removed);
  EXPECT_EQ(removed->status, 200) << removed->body;
  expect_json_error(c.Get("/api/experiments/" + id), 404);
  for (const auto& x : experiment_list(c)) EXPECT_NE(x["id"], id);
}

TEST(ExperimentsApi, BadCreateRequestsAre400AndChangeNothing) {
  auto c = shared_server().client();
  const size_t before = experiment_list(c).size();
  auto post = [&](const std::string& body) {
    return c.Post("/api/experiments", body, "application/json");
  };
  json request = tiny_experiment_request();

  expect_json_error(post("{\"preset\": \"quick\""), 400);               // malformed JSON
  expect_json_error(post(""), 400);                                     // no body
  expect_json_error(post("[1, 2]"), 400);                               // not an object
  expect_json_error(post("{\"preset\": 3}"), 400, "preset");            // wrong type
  expect_json_error(post("{\"presett\": \"quick\"}"), 400, "presett");  // unknown field
  expect_json_error(post("{\"preset\": \"quick\", \"config\": []}"), 400, "config");
  expect_json_error(post(json{{"preset", "no-such-preset"}}.dump()), 400, "preset");

  json unknown = request;
  unknown["config"]["no_such_field"] = 1;
  expect_json_error(post(unknown.dump()), 400, "config.no_such_field");
  json seeds = request;
  seeds["config"]["seeds"] = 0;
  expect_json_error(post(seeds.dump()), 400, "config.seeds");
  seeds["config"]["seeds"] = 1000000;
  expect_json_error(post(seeds.dump()), 400, "config.seeds");
  seeds["config"]["seeds"] = "two";
  expect_json_error(post(seeds.dump()), 400, "config.seeds");
  json env = request;
  env["config"]["environments"] = {"no-such-env"};
  auto r = post(env.dump());
  expect_json_error(r, 400);
  EXPECT_EQ(json::parse(r->body).value("field", "").rfind("config.environments", 0), 0u) << r->body;

  // Form-encoded bodies are not JSON either (and a cross-site form could send them: 403).
  expect_json_error(c.Post("/api/experiments", "preset=quick", "application/x-www-form-urlencoded"),
                    403);
  expect_json_error(c.Post("/api/experiments?dry=1", request.dump(), "application/json"), 400,
                    "dry");

  EXPECT_EQ(experiment_list(c).size(), before);
  EXPECT_TRUE(parse(c.Get("/api/health"))["ok"].get<bool>());
}

TEST(ExperimentsApi, UnknownIdsAre404AndBadIdsAre400) {
  auto c = shared_server().client();
  const size_t before = experiment_list(c).size();
  for (const std::string suffix : {"", "/stages", "/metrics", "/artifacts", "/results",
                                   "/results.csv", "/artifacts/vae/traversal.png"})
    expect_json_error(c.Get("/api/experiments/nosuchexperiment" + suffix), 404);
  expect_json_error(c.Post("/api/experiments/nosuchexperiment/cancel", "", "application/json"),
                    404);
  expect_json_error(c.Delete("/api/experiments/nosuchexperiment", "", "application/json"), 404);
  expect_json_error(c.Get("/api/policies?experiment=nosuchexperiment"), 404);
  expect_json_error(c.Get("/api/experiments/bad%20id"), 400, "experiment");
  auto sneaky = c.Get("/api/experiments/..%2f..%2fetc");
  ASSERT_TRUE(sneaky);
  EXPECT_TRUE(sneaky->status == 400 || sneaky->status == 404) << sneaky->body;
  EXPECT_EQ(experiment_list(c).size(), before);
}

TEST(ExperimentsApi, UnknownRoutesAndMethodsAreJson404) {
  auto c = shared_server().client();
  expect_json_error(c.Get("/api/nothing-here"), 404);
  expect_json_error(c.Get("/api"), 404);
  expect_json_error(c.Put("/api/experiments", "{}", "application/json"), 404);
  expect_json_error(c.Delete("/api/experiments", "", "application/json"), 404);
  auto big = c.Post("/api/experiments", std::string(2 << 20, ' '), "application/json");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
  EXPECT_TRUE(parse(c.Get("/api/health"))["ok"].get<bool>());
}

}  // namespace
}  // namespace gwrl::server::testing
