# gwrl: zero-shot cross-modal RL through a Global Workspace, in one C++ program.
# Libraries live under src/<concept>/, each with its own CMakeLists.txt; the gwrl
# executable is src/main.cpp plus the subcommands in src/cli/.
cmake_minimum_required(VERSION 3.25)
project(gwrl VERSION 0.1.0 LANGUAGES C CXX)

option(GWRL_NATIVE "Optimise for this machine (-O3 -march=native)" ON)
option(GWRL_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GWRL_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(GWRL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; see tools/fuzz.sh)" OFF)
if(GWRL_SANITIZE)
  set(gwrl_static_default OFF)  # the sanitizers' runtimes are shared libraries
else()
  set(gwrl_static_default ON)
endif()
option(GWRL_STATIC "Link the gwrl executable fully statically (cpp-httplib from its source package)"
       ${gwrl_static_default})

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(GwrlDependencies)
include(GwrlTargets)

add_compile_options(-Wall -Wextra)
if(GWRL_NATIVE)
  add_compile_options($<$<CONFIG:Release,RelWithDebInfo>:-O3> -march=native)
endif()
if(GWRL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GWRL_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(NOT GWRL_SANITIZE)
  # Debian ships libstdc++ as a static archive: link it in so the binary runs anywhere.
  add_link_options(-static-libstdc++ -static-libgcc)
endif()

# Lower layers first; a library may only link the ones above it in this list.
add_subdirectory(src/util)
add_subdirectory(src/nn)
add_subdirectory(src/envs)
add_subdirectory(src/models)
add_subdirectory(src/rl)
add_subdirectory(src/store)
add_subdirectory(src/experiment)
add_subdirectory(src/server)

file(GLOB GWRL_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(gwrl src/main.cpp ${GWRL_CLI_SOURCES})
target_include_directories(gwrl PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gwrl PRIVATE gwrl_server gwrl_experiment gwrl_store gwrl_rl gwrl_models
                                   gwrl_envs gwrl_nn gwrl_util nlohmann_json::nlohmann_json)
target_compile_definitions(gwrl PRIVATE GWRL_VERSION="${PROJECT_VERSION}")
if(GWRL_STATIC_LINK)
  # One file that runs on any x86-64 Linux: glibc, libstdc++, libgcc and libgomp included.
  target_link_options(gwrl PRIVATE -static)
endif()

if(GWRL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(GWRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
