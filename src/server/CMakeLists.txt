gwrl_library(gwrl_server gwrl_experiment gwrl_store gwrl_util PkgConfig::HTTPLIB)
# The dashboard (web/) is compiled into the library; `gwrl serve --web-root` overrides it.
include(GwrlEmbed)
gwrl_embed_directory(gwrl_server ${CMAKE_SOURCE_DIR}/web)
