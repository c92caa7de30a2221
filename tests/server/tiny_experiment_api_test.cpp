// API tests that need a finished experiment: one tiny experiment runs to done on the
// real backend (run store + pipeline), then its metrics, artifacts, results, CSV,
// policies and live episodes are checked, good requests and bad. One TEST, because
// ctest runs each test in its own process and the experiment should run only once.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <thread>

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
  // The failing-sensor rows stay out of Figure 3's: switch@10/25/50, flicker 0.1/0.25/0.5 of
  // every policy setting, each with its level and label, and one figure for the environment.
  const json robust = results["robustness"];
  std::set<std::string> labels;
  for (const auto& r : robust) {
    EXPECT_TRUE(r["setting"] == "switch" || r["setting"] == "flicker") << r.dump();
    EXPECT_TRUE(r["level"].is_number()) << r.dump();
    EXPECT_EQ(r["train_modality"], r["test_modality"]) << r.dump();
    labels.insert(r["label"].get<std::string>());
  }
  EXPECT_EQ(labels, (std::set<std::string>{"switch@10", "switch@25", "switch@50", "flicker 0.1",
                                           "flicker 0.25", "flicker 0.5"}));
  EXPECT_EQ(robust.size(), 6 * 4u);  // attr, v, and GW trained on attr or v
  for (const auto& r : rows) EXPECT_FALSE(r.contains("level")) << r.dump();
  ASSERT_EQ(results["robustness_figures"].size(), 1u);
  EXPECT_EQ(results["robustness_figures"][0]["environment"], "simple-shapes");
  EXPECT_EQ(results["robustness_figures"][0]["svg"].get<std::string>().rfind("<svg", 0), 0u);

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
  EXPECT_NE(header.find(",level"), std::string::npos) << header;
  size_t n = 0;
  while (std::getline(lines, line))
    if (!line.empty()) ++n;
  EXPECT_EQ(n, rows.size() + robust.size());  // Figure 3's rows, then the failing-sensor ones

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

// The sensor controls on a GW policy acting from images: cut the camera (it acts from the
// attributes through the same GW; the reconstruction is the image imagined from them), cut
// the attributes instead, add noise, restore; every change is marked with its step; bad
// values are refused and change nothing.
void check_sensors(httplib::Client& c, const std::string& policy) {
  auto r = c.Post("/api/episodes", json{{"policy", policy}, {"modality", "v"}, {"seed", 3}}.dump(),
                  "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  const std::string id = json::parse(r->body)["id"];
  const std::string url = "/api/episodes/" + id + "/sensors";
  auto post = [&](const json& body) { return c.Post(url, body.dump(), "application/json"); };
  const json first = json::parse(r->body)["frame"];
  EXPECT_EQ(first["sensors"]["reading"], "v");
  EXPECT_EQ(first["reconstruction"]["from"], "attr");
  EXPECT_TRUE(first["input_changes"].empty());

  json f = parse(post({{"camera", false}}))["frame"];
  EXPECT_EQ(f["step"], 0);
  EXPECT_EQ(f["sensors"]["camera"], false);
  EXPECT_EQ(f["sensors"]["reading"], "attr");
  EXPECT_EQ(f["reconstruction"]["from"], "attr");
  EXPECT_NE(f["reconstruction"]["caption"].get<std::string>().find("camera cut"),
            std::string::npos);
  f = parse(c.Post("/api/episodes/" + id + "/step", "", "application/json"))["frame"];
  EXPECT_EQ(f["step"], 1);
  EXPECT_EQ(f["sensors"]["reading"], "attr");  // the cut holds for the frames that follow

  f = parse(post({{"camera", true}, {"attributes", false}, {"noise", 0.25}}))["frame"];
  EXPECT_EQ(f["sensors"]["reading"], "v");
  EXPECT_EQ(f["sensors"]["noise"], 0.25);
  EXPECT_EQ(f["reconstruction"]["from"], "v");
  EXPECT_NE(f["reconstruction"]["caption"].get<std::string>().find("attributes cut"),
            std::string::npos);
  f = parse(post({{"attributes", true}, {"noise", 0}}))["frame"];
  EXPECT_EQ(f["sensors"]["reading"], "v");
  EXPECT_EQ(f["reconstruction"]["from"], "attr");
  f = parse(post({{"camera", false}, {"attributes", false}}))["frame"];
  EXPECT_EQ(f["sensors"]["reading"], "none");
  EXPECT_TRUE(f["reconstruction"].is_null());
  f = parse(post({{"camera", true}, {"attributes", true}}))["frame"];
  const json changes = f["input_changes"];
  ASSERT_EQ(changes.size(), 5u) << changes.dump();
  const std::vector<int> steps = {0, 1, 1, 1, 1};
  for (size_t i = 0; i < changes.size(); ++i) EXPECT_EQ(changes[i]["step"], steps[i]);
  EXPECT_EQ(changes[0]["label"], "camera cut");
  EXPECT_EQ(changes[1]["label"], "attributes cut, noise 0.25");
  EXPECT_EQ(changes[4]["label"], "both sensors");
  // Setting what is already set is no change.
  EXPECT_EQ(parse(post({{"camera", true}}))["frame"]["input_changes"].size(), 5u);

  expect_json_error(post({{"camera", "off"}}), 400, "camera");
  expect_json_error(post({{"attributes", 0}}), 400, "attributes");
  expect_json_error(post({{"noise", -0.1}}), 400, "noise");
  expect_json_error(post({{"noise", 11}}), 400, "noise");
  expect_json_error(post({{"noise", "loud"}}), 400, "noise");
  expect_json_error(post({{"microphone", false}}), 400, "microphone");
  expect_json_error(c.Post(url, "{not json", "application/json"), 400);
  expect_json_error(c.Post(url + "?x=1", "{}", "application/json"), 400, "x");
  expect_json_error(c.Post("/api/episodes/ep999999/sensors", "{}", "application/json"), 404);
  // The access policy of every state change: JSON only, same origin only.
  expect_json_error(c.Post(url, json{{"camera", false}}.dump(), "text/plain"), 403);
  httplib::Headers evil = {{"Origin", "http://evil.example"}};
  expect_json_error(c.Post(url, evil, json{{"camera", false}}.dump(), "application/json"), 403);
  const json now = parse(c.Get("/api/episodes/" + id))["frame"];
  EXPECT_EQ(now["sensors"]["camera"], true);
  EXPECT_EQ(now["input_changes"].size(), 5u);
  EXPECT_EQ(now["step"], 1);

  // Once the episode is over the sensors cannot change.
  std::string stream;
  c.Get("/api/episodes/" + id + "/stream?interval_ms=0", [&](const char* data, size_t n) {
    stream.append(data, n);
    return true;
  });
  EXPECT_TRUE(parse(c.Get("/api/episodes/" + id))["frame"]["done"].get<bool>());
  expect_json_error(post({{"camera", false}}), 409);
  c.Delete("/api/episodes/" + id, "", "application/json");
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

size_t csv_lines(const std::string& body, std::string* header = nullptr) {
  std::stringstream lines(body);
  std::string line;
  size_t n = 0;
  while (std::getline(lines, line))
    if (!line.empty() && n++ == 0 && header) *header = line;
  return n ? n - 1 : 0;
}

// Per-seed rows and every metric point, as JSON and CSV.
void check_exports(httplib::Client& c, const std::string& id) {
  const std::string base = "/api/experiments/" + id;
  const json seeds = parse(c.Get(base + "/results/seeds"));
  const json results = parse(c.Get(base + "/results"));
  ASSERT_FALSE(seeds["rows"].empty());
  // Two seeds behind every bar and every failing-sensor point; only the latter have a level.
  size_t behind = 0, levelled = 0;
  for (const char* part : {"rows", "robustness"})
    for (const auto& b : results[part]) behind += b["seeds"].get<size_t>();
  for (const auto& r : seeds["rows"]) levelled += r.contains("level");
  EXPECT_EQ(seeds["rows"].size(), behind);
  EXPECT_EQ(levelled, 2 * results["robustness"].size());
  for (const auto& r : seeds["rows"])
    for (const char* k : {"environment", "representation", "train_modality", "test_modality",
                          "seed", "normalised_return", "mean_return", "random_return", "stage"})
      EXPECT_TRUE(r.contains(k)) << k << " in " << r.dump();
  auto csv = c.Get(base + "/results/seeds.csv");
  ASSERT_TRUE(csv);
  EXPECT_EQ(csv->status, 200);
  EXPECT_NE(csv->get_header_value("Content-Disposition").find("-seeds.csv"), std::string::npos);
  std::string header;
  EXPECT_EQ(csv_lines(csv->body, &header), seeds["rows"].size());
  EXPECT_EQ(header.rfind("environment,regime,representation", 0), 0u) << header;

  // Full series: nothing thinned, and the CSV has one line per point.
  const json full = parse(c.Get(base + "/metrics?full=true"))["metrics"];
  size_t points = 0;
  for (const auto& [stage, series] : full.items())
    for (const auto& [name, p] : series.items()) points += p.size();
  auto mcsv = c.Get(base + "/metrics.csv");
  ASSERT_TRUE(mcsv);
  EXPECT_EQ(mcsv->status, 200);
  EXPECT_NE(mcsv->get_header_value("Content-Type").find("text/csv"), std::string::npos);
  EXPECT_EQ(csv_lines(mcsv->body, &header), points);
  EXPECT_EQ(header, "stage,stage_key,metric,step,value");
  std::string one;  // a stage that recorded points
  for (const auto& [stage, series] : full.items())
    if (one.empty() && !series.empty()) one = stage;
  ASSERT_FALSE(one.empty());
  auto stage_csv = c.Get(base + "/metrics.csv?stage=" + one);
  ASSERT_TRUE(stage_csv);
  EXPECT_EQ(stage_csv->status, 200);
  EXPECT_EQ(stage_csv->body.find("\n" + one + ",") != std::string::npos, true);
  expect_json_error(c.Get(base + "/metrics?full=maybe"), 400, "full");
  expect_json_error(c.Get(base + "/metrics.csv?stage=999999"), 404, "stage");
  expect_json_error(c.Get("/api/experiments/999999/results/seeds"), 404);
}

// Interactive traversals: an item's latents, decodes of every space, and bad requests.
void check_latents(httplib::Client& c, const std::string& id) {
  const std::string base = "/api/experiments/" + id + "/stages/";
  std::string vae, gw, dataset;
  const json stages = parse(c.Get("/api/experiments/" + id + "/stages"));  // named: see above
  for (const auto& s : stages["stages"]) {
    if (s["kind"] == "vae") vae = s["id"];
    if (s["kind"] == "gw") gw = s["id"];
    if (s["kind"] == "dataset") dataset = s["id"];
  }
  ASSERT_FALSE(vae.empty() || gw.empty());
  const json item = parse(c.Get(base + gw + "/latents?item=3"));
  EXPECT_EQ(item["item"], 3);
  EXPECT_EQ(item["image"].get<std::string>().rfind("data:image/png;base64,", 0), 0u);
  std::set<std::string> names;
  for (const auto& sp : item["spaces"]) {
    names.insert(sp["name"]);
    EXPECT_EQ(sp["values"].size(), sp["dim"].get<size_t>()) << sp.dump();
    auto r =
        c.Post(base + gw + "/decode", json{{"space", sp["name"]}, {"latent", sp["values"]}}.dump(),
               "application/json");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200) << r->body;
    const json out = json::parse(r->body);
    EXPECT_EQ(out["image"].get<std::string>().rfind("data:image/png;base64,", 0), 0u);
    // Through the GW every space shows both domains: an image and attributes.
    EXPECT_EQ(out["attributes"]["values"].size(), item["attributes"]["names"].size()) << sp["name"];
  }
  EXPECT_EQ(names, (std::set<std::string>{"gw", "attr", "vae"}));
  const json vitem = parse(c.Get(base + vae + "/latents"));
  ASSERT_EQ(vitem["spaces"].size(), 1u);
  const json z = vitem["spaces"][0]["values"];
  auto decode = [&](const std::string& stage, const json& body) {
    return c.Post(base + stage + "/decode", body.dump(), "application/json");
  };
  auto ok = decode(vae, {{"space", "vae"}, {"latent", z}});
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body;
  // Moving one dimension changes the picture.
  json moved = z;
  moved[0] = moved[0].get<double>() > 0 ? -3.5 : 3.5;
  EXPECT_NE(json::parse(decode(vae, {{"space", "vae"}, {"latent", moved}})->body)["image"],
            json::parse(ok->body)["image"]);

  json shorter = z;
  shorter.erase(shorter.size() - 1);
  expect_json_error(decode(vae, {{"space", "vae"}, {"latent", shorter}}), 400, "latent");
  json far = z;
  far[1] = 1e6;
  expect_json_error(decode(vae, {{"space", "vae"}, {"latent", far}}), 400, "latent[1]");
  json text = z;
  text[0] = "x";
  expect_json_error(decode(vae, {{"space", "vae"}, {"latent", text}}), 400, "latent[0]");
  auto nan =
      c.Post(base + vae + "/decode", "{\"space\": \"vae\", \"latent\": [NaN]}", "application/json");
  expect_json_error(nan, 400);
  expect_json_error(decode(vae, {{"space", "gw"}, {"latent", z}}), 400, "space");
  expect_json_error(decode(vae, {{"latent", z}}), 400, "space");
  expect_json_error(decode(vae, {{"space", "vae"}, {"latent", z}, {"extra", 1}}), 400, "extra");
  expect_json_error(c.Get(base + vae + "/latents?item=99999999"), 400, "item");
  expect_json_error(c.Get(base + vae + "/latents?item=-1"), 400, "item");
  expect_json_error(decode(dataset, {{"space", "vae"}, {"latent", z}}), 404, "stage");
  expect_json_error(decode("999999", {{"space", "vae"}, {"latent", z}}), 404, "stage");
  // Not JSON: refused before any decoding.
  auto plain =
      c.Post(base + vae + "/decode", json{{"space", "vae"}, {"latent", z}}.dump(), "text/plain");
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->status, 403);
  // A burst past the rate limit (rate_limit_test.cpp checks the bucket itself) is answered
  // 200 or 429, and the server keeps serving.
  for (int i = 0; i < 60; ++i) {
    auto r = decode(vae, {{"space", "vae"}, {"latent", z}});
    ASSERT_TRUE(r);
    EXPECT_TRUE(r->status == 200 || r->status == 429) << r->status << " " << r->body;
    if (r->status == 429) {
      EXPECT_EQ(r->get_header_value("Retry-After"), "1");
    }
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  EXPECT_EQ(decode(vae, {{"space", "vae"}, {"latent", z}})->status, 200);
}

// The same experiment again reuses the first's outputs; a reused stage records no points,
// so its series are those of the stage that computed its output, in the JSON and the CSV.
void check_reused_metrics(httplib::Client& c, const std::string& id) {
  const std::string again = run_tiny_experiment(c);
  std::map<std::string, std::string> first_of_key;
  const json first_stages = parse(c.Get("/api/experiments/" + id + "/stages"))["stages"];
  for (const auto& s : first_stages) first_of_key[s["key"]] = s["id"];
  const json first = parse(c.Get("/api/experiments/" + id + "/metrics?full=true"))["metrics"];
  const json second = parse(c.Get("/api/experiments/" + again + "/metrics?full=true"))["metrics"];
  int reused_with_points = 0;
  const json second_stages = parse(c.Get("/api/experiments/" + again + "/stages"))["stages"];
  for (const auto& s : second_stages) {
    if (!s["cached"].get<bool>()) continue;
    const json& own = second.at(s["id"].get<std::string>());
    EXPECT_EQ(own, first.at(first_of_key.at(s["key"]))) << s["key"];
    reused_with_points += !own.empty();
  }
  EXPECT_GT(reused_with_points, 0);
  auto csv = c.Get("/api/experiments/" + again + "/metrics.csv");
  ASSERT_TRUE(csv);
  size_t rows = 0;
  for (const auto& [stage, series] : second.items())
    for (const auto& [name, points] : series.items()) rows += points.size();
  EXPECT_EQ(size_t(std::count(csv->body.begin(), csv->body.end(), '\n')), rows + 1);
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
  {
    SCOPED_TRACE("exports");
    check_exports(c, id);
  }
  {
    SCOPED_TRACE("latents");
    check_latents(c, id);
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
    SCOPED_TRACE("sensors");
    check_sensors(c, gw_policy);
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
  {
    SCOPED_TRACE("a reused stage's metrics");
    check_reused_metrics(c, id);
  }
  EXPECT_TRUE(parse(c.Get("/api/health"))["ok"].get<bool>());
}

}  // namespace
}  // namespace gwrl::server::testing
