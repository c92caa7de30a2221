gwrl_library(gwrl_store gwrl_util gwrl_sqlite3)
