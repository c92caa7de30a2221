# One GoogleTest executable per library, from tests/<library>/*.cpp.
find_package(GTest REQUIRED)
include(GoogleTest)

gwrl_test_suite(util gwrl_util)
gwrl_test_suite(nn gwrl_nn)
gwrl_test_suite(envs gwrl_envs)
gwrl_test_suite(models gwrl_models)
gwrl_test_suite(rl gwrl_rl)
gwrl_test_suite(store gwrl_store)
gwrl_test_suite(experiment gwrl_experiment)
gwrl_test_suite(server gwrl_server)
gwrl_test_suite(cli gwrl_util)
add_subdirectory(e2e)
