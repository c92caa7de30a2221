gwrl_library(gwrl_rl gwrl_models gwrl_nn gwrl_envs gwrl_util Eigen3::Eigen OpenMP::OpenMP_CXX
              nlohmann_json::nlohmann_json)
