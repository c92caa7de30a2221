// Former field names of the trainers' configs (see config_reader.h).
#include "util/config_reader.h"

namespace gwrl {

std::string current_name(const std::string& name, const FormerNames& former) {
  const auto it = former.find(name);
  return it == former.end() ? name : it->second;
}

nlohmann::json with_current_names(const nlohmann::json& j, const FormerNames& former) {
  if (!j.is_object()) return j;
  nlohmann::json out = nlohmann::json::object();
  for (auto it = j.begin(); it != j.end(); ++it) out[current_name(it.key(), former)] = *it;
  return out;
}

}  // namespace gwrl
