gwrl_library(gwrl_models gwrl_nn gwrl_envs gwrl_util Eigen3::Eigen nlohmann_json::nlohmann_json)
