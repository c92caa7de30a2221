gwrl_library(gwrl_experiment gwrl_rl gwrl_models gwrl_envs gwrl_store gwrl_nn gwrl_util
              nlohmann_json::nlohmann_json)
