gwrl_library(gwrl_util nlohmann_json::nlohmann_json gwrl_stb Threads::Threads)
