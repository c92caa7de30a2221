gwrl_library(gwrl_envs gwrl_util)
