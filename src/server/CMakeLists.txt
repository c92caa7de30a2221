gwrl_library(gwrl_server gwrl_experiment gwrl_rl gwrl_models gwrl_envs gwrl_store gwrl_util
              gwrl_httplib nlohmann_json::nlohmann_json)
# The dashboard (web/) is compiled into the library; `gwrl serve --web-root` overrides it.
include(GwrlEmbed)
gwrl_embed_directory(gwrl_server ${CMAKE_SOURCE_DIR}/web)
