// API tests that need a finished experiment: one tiny experiment runs to done on the
// real backend (run store + pipeline), then its metrics, artifacts, results, CSV,
// policies and live episodes are checked, good requests and bad. One TEST, because
// ctest runs each test in its own process and the experiment should run only once.
#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "server/server_fixture.h"

namespace gwrl::server::testing {
namespace {

void expect_frame(const json& f) {
  for (const char* key :
       {"step", "done", "reward", "action", "attributes", "image", "reconstruction"})
    EXPECT_TRUE(f.contains(key)) << key << " missing in frame";
  EXPECT_EQ(f["image"].get<std::string>().rfind("data:image/png;base64,", 0), 0u);
  const json& a = f["attributes"];
  EXPECT_EQ(a["names"].size(), a["values"].size());
  EXPECT_FALSE(a["values"].empty());
  EXPECT_TRUE(f["reconstruction"].contains("from"));
  EXPECT_EQ(f["reconstruction"]["image"].get<std::string>().rfind("data:image/png;base64,", 0), 0u);
}

void check_finished_experiment(httplib::Client& c, const std::string& id) {
  const json e = parse(c.Get("/api/experiments/" + id));
  EXPECT_EQ(e["status"], "done");
  EXPECT_DOUBLE_EQ(e["progress"].get<double>(), 1.0);
  // Named: a range-for over a member of a temporary would read a destroyed object.
  const json all_stages = parse(c.Get("/api/experiments/" + id + "/stages"));
  ASSERT_FALSE(all_stages["stages"].empty());
  for (const auto& s : all_stages["stages"]) EXPECT_EQ(s["status"], "done") << s.dump();

  const json metrics = parse(c.Get("/api/experiments/" + id + "/metrics"))["metrics"];
  ASSERT_TRUE(metrics.is_object());
  ASSERT_FALSE(metrics.empty());
  const std::string stage = metrics.begin().key();
  const json one = parse(c.Get("/api/experiments/" + id + "/metrics?stage=" + stage))["metrics"];
  ASSERT_EQ(one.size(), 1u);
  for (const auto& [name, points] : one[stage].items()) {
    ASSERT_FALSE(points.empty()) << name;
    EXPECT_EQ(points[0].size(), 2u) << name;  // [step, value]
  }

  // The VAE stage's held-out evaluation carries the linear probe beside its baseline.
  std::string vae_stage, dataset_stage;
  for (const auto& s : all_stages["stages"]) {
    if (s["kind"] == "vae") vae_stage = s["id"];
    if (s["kind"] == "dataset") dataset_stage = s["id"];
  }
  ASSERT_FALSE(vae_stage.empty()) << all_stages.dump();
  const json ev = parse(c.Get("/api/experiments/" + id + "/stages/" + vae_stage + "/evaluation"));
  EXPECT_EQ(ev["stage"], vae_stage);
  for (const char* k : {"vae/recon_mse", "probe/class_accuracy", "probe_constant/class_accuracy",
                        "probe/x_px", "probe_constant/x_px", "probe_items/test"})
    EXPECT_TRUE(ev["evaluation"].contains(k)) << k << " in " << ev.dump();
  if (!dataset_stage.empty())
    expect_json_error(c.Get("/api/experiments/" + id + "/stages/" + dataset_stage + "/evaluation"),
                      404, "stage");
  expect_json_error(c.Get("/api/experiments/" + id + "/stages/999999/evaluation"), 404, "stage");
  expect_json_error(c.Get("/api/experiments/" + id + "/stages/x.y/evaluation"), 404, "stage");

  const json artifacts = parse(c.Get("/api/experiments/" + id + "/artifacts"))["artifacts"];
  ASSERT_FALSE(artifacts.empty());
  std::set<std::string> kinds;
  for (const auto& a : artifacts) kinds.insert(a.value("kind", ""));
  for (const char* kind : {"traversal", "reconstruction", "translation"})
    EXPECT_TRUE(kinds.count(kind)) << kind;
  auto png =
      c.Get("/api/experiments/" + id + "/artifacts/" + artifacts[0]["name"].get<std::string>());
  ASSERT_TRUE(png);
  EXPECT_EQ(png->status, 200);
  EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(png->body.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));

  const json results = parse(c.Get("/api/experiments/" + id + "/results"));
  const json rows = results["rows"];
  ASSERT_FALSE(rows.empty());
  std::set<std::string> settings;
  for (const auto& r : rows) {
    settings.insert(r["setting"].get<std::string>());
    EXPECT_LE(r["ci_low"].get<double>(), r["mean"].get<double>() + 1e-9) << r.dump();
    EXPECT_GE(r["ci_high"].get<double>(), r["mean"].get<double>() - 1e-9) << r.dump();
  }
  for (const char* s : {"unimodal", "multimodal", "cross-modal"})
    EXPECT_TRUE(settings.count(s)) << s;

  auto csv = c.Get("/api/experiments/" + id + "/results.csv");
  ASSERT_TRUE(csv);
  EXPECT_EQ(csv->status, 200);
  EXPECT_NE(csv->get_header_value("Content-Type").find("text/csv"), std::string::npos);
  EXPECT_NE(csv->get_header_value("Content-Disposition").find("attachment"), std::string::npos);
  std::stringstream lines(csv->body);
  std::string header, line;
  std::getline(lines, header);
  for (const char* col : {"environment", "regime", "representation", "train_modality",
                          "test_modality", "mean", "ci_low", "ci_high"})
    EXPECT_NE(header.find(col), std::string::npos) << col;
  size_t n = 0;
  while (std::getline(lines, line))
    if (!line.empty()) ++n;
  EXPECT_EQ(n, rows.size());

  const json policies = parse(c.Get("/api/policies?experiment=" + id))["policies"];
  ASSERT_FALSE(policies.empty());
  for (const auto& p : policies) {
    EXPECT_EQ(p["experiment"], id);
    EXPECT_TRUE(p.contains("id") && p.contains("train_modality") && p.contains("label"));
  }
}

void check_bad_queries(httplib::Client& c, const std::string& id) {
  const std::string base = "/api/experiments/" + id;
  expect_json_error(c.Get(base + "/metrics?stage=no-such-stage"), 404);
  expect_json_error(c.Get(base + "/metrics?stage=../x"), 400, "stage");
  expect_json_error(c.Get(base + "/metrics?step=3"), 400, "step");
  expect_json_error(c.Get(base + "/artifacts/../../../etc/passwd"), 400, "artifact");
  expect_json_error(c.Get(base + "/artifacts/%2e%2e/%2e%2e/etc/passwd"), 400, "artifact");
  expect_json_error(c.Get(base + "/artifacts/no-such-artifact.png"), 404);
  expect_json_error(c.Post(base + "/cancel", "{bad", "application/json"), 400);
  expect_json_error(c.Post(base + "/cancel", "{\"force\": true}", "application/json"), 400,
                    "force");
  // Deleting or cancelling a finished experiment is fine to refuse, never a crash.
  auto again = c.Post(base + "/cancel", "", "application/json");
  ASSERT_TRUE(again);
  EXPECT_TRUE(again->status == 200 || again->status == 409) << again->body;
  EXPECT_EQ(parse(c.Get(base))["status"], "done");
}

void check_episodes(httplib::Client& c, const std::string& policy) {
  for (const std::string modality : {"attr", "v"}) {
    auto r = c.Post("/api/episodes",
                    json{{"policy", policy}, {"modality", modality}, {"seed", 7}}.dump(),
                    "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 201) << r->body;
    const json created = json::parse(r->body);
    const std::string id = created["id"];
    expect_frame(created["frame"]);
    EXPECT_EQ(created["frame"]["step"], 0);
    EXPECT_EQ(created["frame"]["modality"], modality);
    // The reconstruction comes from the modality the policy is not acting from.
    EXPECT_NE(created["frame"]["reconstruction"]["from"], modality);

    const json stepped =
        parse(c.Post("/api/episodes/" + id + "/step", "", "application/json"))["frame"];
    expect_frame(stepped);
    EXPECT_EQ(stepped["step"], 1);
    EXPECT_EQ(parse(c.Get("/api/episodes/" + id))["frame"]["step"], 1);

    // Streaming continues from step 1 and ends with an "end" event.
    std::string stream;
    auto s =
        c.Get("/api/episodes/" + id + "/stream?interval_ms=0", [&](const char* data, size_t n) {
          stream.append(data, n);
          return true;
        });
    ASSERT_TRUE(s);
    EXPECT_EQ(s->status, 200);
    EXPECT_NE(stream.find("event: frame\ndata: {"), std::string::npos);
    EXPECT_NE(stream.find("event: end\n"), std::string::npos);
    const json last = parse(c.Get("/api/episodes/" + id))["frame"];
    EXPECT_TRUE(last["done"].get<bool>());
    expect_json_error(c.Post("/api/episodes/" + id + "/step", "", "application/json"), 409);

    EXPECT_EQ(c.Delete("/api/episodes/" + id, "", "application/json")->status, 200);
    expect_json_error(c.Get("/api/episodes/" + id), 404);
  }
}

void check_bad_episode_requests(httplib::Client& c, const std::string& policy) {
  auto post = [&](const std::string& body) {
    return c.Post("/api/episodes", body, "application/json");
  };
  expect_json_error(post("{not json"), 400);
  expect_json_error(post(json{{"modality", "v"}}.dump()), 400, "policy");
  expect_json_error(post(json{{"policy", policy}}.dump()), 400, "modality");
  expect_json_error(post(json{{"policy", policy}, {"modality", "sound"}}.dump()), 400, "modality");
  expect_json_error(post(json{{"policy", policy}, {"modality", "v"}, {"seed", -1}}.dump()), 400,
                    "seed");
  expect_json_error(post(json{{"policy", policy}, {"modality", "v"}, {"speed", 2}}.dump()), 400,
                    "speed");
  expect_json_error(post(json{{"policy", "no-such-policy"}, {"modality", "v"}}.dump()), 404,
                    "policy");
  expect_json_error(post(json{{"policy", "../x"}, {"modality", "v"}}.dump()), 400, "policy");
  expect_json_error(c.Get("/api/episodes/ep999999"), 404);
  expect_json_error(c.Post("/api/episodes/ep999999/step", "", "application/json"), 404);
  expect_json_error(c.Delete("/api/episodes/ep999999", "", "application/json"), 404);
  auto r = post(json{{"policy", policy}, {"modality", "attr"}}.dump());
  ASSERT_EQ(r->status, 201) << r->body;
  const std::string id = json::parse(r->body)["id"];
  expect_json_error(c.Get("/api/episodes/" + id + "/stream?interval_ms=99999"), 400, "interval_ms");
  expect_json_error(c.Get("/api/episodes/" + id + "/stream?interval_ms=fast"), 400, "interval_ms");
  // None of that moved the episode.
  EXPECT_EQ(parse(c.Get("/api/episodes/" + id))["frame"]["step"], 0);
  c.Delete("/api/episodes/" + id, "", "application/json");
}

TEST(TinyExperimentApi, ResultsPoliciesAndLiveEpisodes) {
  auto c = shared_server().client();
  const std::string id = run_tiny_experiment(c);
  {
    SCOPED_TRACE("finished experiment");
    check_finished_experiment(c, id);
  }
  {
    SCOPED_TRACE("bad queries");
    check_bad_queries(c, id);
  }
  const json policies = parse(c.Get("/api/policies?experiment=" + id))["policies"];
  std::string gw_policy, attr_policy;
  for (const auto& p : policies) {
    if (p["representation"] == "gw" && gw_policy.empty()) gw_policy = p["id"];
    if (p["representation"] == "attr" && attr_policy.empty()) attr_policy = p["id"];
  }
  ASSERT_FALSE(gw_policy.empty()) << policies.dump();
  ASSERT_FALSE(attr_policy.empty()) << policies.dump();
  {
    SCOPED_TRACE("episodes");
    check_episodes(c, gw_policy);
  }
  {
    SCOPED_TRACE("bad episode requests");
    check_bad_episode_requests(c, gw_policy);
    // A unimodal attribute policy has no image pathway.
    expect_json_error(
        c.Post("/api/episodes", json{{"policy", attr_policy}, {"modality", "v"}}.dump(),
               "application/json"),
        400, "modality");
    auto ok = c.Post("/api/episodes", json{{"policy", attr_policy}, {"modality", "attr"}}.dump(),
                     "application/json");
    ASSERT_TRUE(ok);
    EXPECT_EQ(ok->status, 201) << ok->body;
    EXPECT_TRUE(json::parse(ok->body)["frame"]["reconstruction"].is_null());
  }
  EXPECT_TRUE(parse(c.Get("/api/health"))["ok"].get<bool>());
}

}  // namespace
}  // namespace gwrl::server::testing
