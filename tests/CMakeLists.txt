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

# Robustness (docs/security.md): libFuzzer targets under ASan+UBSan, built by clang in
# build/fuzz (skipped, exit 77, without clang's fuzzer runtime), and fault injection
# against the built binary: SIGKILLs with resume, a full disk, a corrupted cache.
add_test(NAME fuzz_smoke COMMAND ${CMAKE_SOURCE_DIR}/tools/fuzz.sh --runs 3000
                                 --build-dir ${CMAKE_BINARY_DIR}/fuzz)
set_tests_properties(fuzz_smoke PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 LABELS fuzz)
find_program(GWRL_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME faults_kill_resume
         COMMAND ${GWRL_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/faults/kill_resume.py
                 --gwrl $<TARGET_FILE:gwrl> --kills 5)
set_tests_properties(faults_kill_resume PROPERTIES TIMEOUT 600 LABELS faults)
add_test(NAME faults_disk
         COMMAND ${GWRL_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/faults/disk_faults.py --gwrl $<TARGET_FILE:gwrl>)
set_tests_properties(faults_disk PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77 LABELS faults)
add_subdirectory(static)

# The Slurm executor against a one-node cluster the test starts in a temporary directory
# (munged, slurmctld, slurmd as root; skipped, exit 77, when they are not installed), and
# the launch form's executor block in headless Chromium when node and chromium are found
# (GWRL_NODE and GWRL_CHROMIUM: found by e2e/, added above).
set(GWRL_SLURM_BROWSER)
if(GWRL_NODE AND GWRL_CHROMIUM)
  set(GWRL_SLURM_BROWSER --node ${GWRL_NODE} --chromium ${GWRL_CHROMIUM})
endif()
add_test(NAME slurm COMMAND ${GWRL_PYTHON3} ${CMAKE_SOURCE_DIR}/tests/slurm/slurm_test.py
                            --gwrl $<TARGET_FILE:gwrl> ${GWRL_SLURM_BROWSER})
set_tests_properties(slurm PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 LABELS slurm)

# Every tracked .cpp/.h as .clang-format lays it out (Debian's clang-format 14).
add_test(NAME format COMMAND ${CMAKE_SOURCE_DIR}/tools/format.sh --check)
set_tests_properties(format PROPERTIES SKIP_RETURN_CODE 77 LABELS style)
