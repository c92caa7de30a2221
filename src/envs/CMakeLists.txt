gwrl_library(gwrl_envs gwrl_util nlohmann_json::nlohmann_json)
# The data of assets/ (the Factory scene) is compiled into the library (src/envs/assets.h).
include(GwrlEmbed)
gwrl_embed_directory(gwrl_envs ${CMAKE_SOURCE_DIR}/assets HEADER envs/assets.h
                     NAMESPACE gwrl::envs TYPE EmbeddedAsset FUNCTION embedded_assets)
