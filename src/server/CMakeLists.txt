gwrl_library(gwrl_server gwrl_experiment gwrl_store gwrl_util PkgConfig::HTTPLIB)
