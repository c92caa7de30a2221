gwrl_library(gwrl_rl gwrl_models gwrl_nn gwrl_envs gwrl_util)
