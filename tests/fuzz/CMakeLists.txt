# libFuzzer targets (configured only with -DGWRL_FUZZ=ON and clang, by tools/fuzz.sh):
# one executable per reader of untrusted bytes; seeds in corpus/<target>/, inputs that
# once crashed in regressions/<target>/.
set(GWRL_FUZZ_TARGETS config checkpoint dataset store router)
set(fuzz_libs_config gwrl_experiment)
set(fuzz_libs_checkpoint gwrl_nn)
set(fuzz_libs_dataset gwrl_envs)
set(fuzz_libs_store gwrl_store)
set(fuzz_libs_router gwrl_server gwrl_experiment)
add_custom_target(fuzz_all)
foreach(t ${GWRL_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_include_directories(fuzz_${t} PRIVATE ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(fuzz_${t} PRIVATE ${fuzz_libs_${t}})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all fuzz_${t})
endforeach()
