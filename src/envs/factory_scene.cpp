// The checked JSON reader of the Factory scene file (factory_scene.h).
#include "envs/factory_scene.h"

#include <stdexcept>
#include <string_view>

#include "util/settings.h"

namespace gwrl::envs::factory {
namespace {

std::string describe(const nlohmann::json& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

// Messages are built by appending: GCC 12 warns falsely (-Wrestrict) on "literal" + string.
template <typename... Parts>
std::string cat(const Parts&... parts) {
  std::string s;
  (s += ... += parts);
  return s;
}

std::string quote(std::string_view key) { return cat("'", key, "'"); }

}  // namespace

SceneReader::SceneReader(const nlohmann::json& j, std::string path)
    : j_(&j), path_(std::move(path)) {
  if (!j.is_object()) fail(cat("expected a JSON object, got ", describe(j)));
  seen_.insert("comment");
}

void SceneReader::fail(const std::string& what) const {
  std::string message = "factory scene: ";
  message += path_.empty() ? "top level" : path_;
  message += ": ";
  message += what;
  throw std::invalid_argument(message);
}

std::string SceneReader::child_path(const char* key) const {
  return path_.empty() ? std::string(key) : cat(path_, ".", key);
}

bool SceneReader::has(const char* key) const { return j_->contains(key); }

const nlohmann::json& SceneReader::at(const char* key) const {
  seen_.insert(key);
  auto it = j_->find(key);
  if (it == j_->end()) fail(cat("missing field ", quote(key)));
  return *it;
}

namespace {

using nlohmann::json;

// A value checked by the settings' validator (util/settings.h), as every setting is: its
// errors name the value's JSON path in the scene ("lighting.ambient: must be in [0, 1]").
json checked(const Setting& s, const json& v, const std::string& path) {
  try {
    return s.check(v, path);
  } catch (const SettingError& e) {
    throw std::invalid_argument("factory scene: " + std::string(e.what()));
  }
}

Setting number_setting(const char* key, float lo, float hi) {
  return {key, Setting::Type::kNumber, lo, hi, lo, {}, ""};
}

}  // namespace

float SceneReader::number(const char* key, float lo, float hi) const {
  return checked(number_setting(key, lo, hi), at(key), child_path(key)).get<float>();
}

int SceneReader::integer(const char* key, int lo, int hi) const {
  const Setting s{key, Setting::Type::kInt, double(lo), double(hi), double(lo), {}, ""};
  return checked(s, at(key), child_path(key)).get<int>();
}

std::string SceneReader::text(const char* key) const {
  return checked(Setting::string(key, "", "", "", ""), at(key), child_path(key)).get<std::string>();
}

std::vector<float> SceneReader::numbers(const char* key, float lo, float hi) const {
  const json& v = at(key);
  if (!v.is_array())
    throw std::invalid_argument("factory scene: " + child_path(key) +
                                ": must be a list of numbers (got " + show_json(v) + ")");
  const Setting s = number_setting(key, lo, hi);
  std::vector<float> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.push_back(checked(s, v[i], child_path(key) + "[" + std::to_string(i) + "]").get<float>());
  return out;
}

std::array<float, 2> SceneReader::pair(const char* key, float lo, float hi) const {
  const std::vector<float> v = numbers(key, lo, hi);
  if (v.size() != 2) fail(cat(quote(key), " must hold 2 numbers, got ", std::to_string(v.size())));
  return {v[0], v[1]};
}

std::array<float, 2> SceneReader::interval(const char* key, float lo, float hi) const {
  const std::array<float, 2> v = pair(key, lo, hi);
  if (!(v[0] < v[1])) fail(cat(quote(key), " must be [from, to] with from < to"));
  return v;
}

std::array<float, 3> SceneReader::colour(const char* key) const {
  const std::vector<float> v = numbers(key, 0, 1);
  if (v.size() != 3)
    fail(cat(quote(key), " must be an RGB colour of 3 numbers in [0, 1], got ",
             std::to_string(v.size()), " numbers"));
  return {v[0], v[1], v[2]};
}

SceneReader SceneReader::object(const char* key) const {
  return SceneReader(at(key), child_path(key));
}

std::vector<SceneReader> SceneReader::objects(const char* key) const {
  const nlohmann::json& v = at(key);
  if (!v.is_array()) fail(cat(quote(key), " must be a list of objects, got ", describe(v)));
  std::vector<SceneReader> out;
  for (size_t i = 0; i < v.size(); ++i)
    out.emplace_back(v[i], cat(child_path(key), "[", std::to_string(i), "]"));
  return out;
}

std::vector<std::string> SceneReader::keys() const {
  std::vector<std::string> out;
  for (auto it = j_->begin(); it != j_->end(); ++it)
    if (it.key() != "comment") out.push_back(it.key());
  return out;
}

void SceneReader::finish() const {
  for (auto it = j_->begin(); it != j_->end(); ++it)
    if (!seen_.count(it.key())) fail(cat("unknown field ", quote(it.key())));
}

}  // namespace gwrl::envs::factory
