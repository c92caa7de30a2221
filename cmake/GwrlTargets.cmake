# gwrl_library(NAME DEPS...): a static library from every .cpp in the current source
# directory, with src/ on the include path. Header-only directories become INTERFACE.
function(gwrl_library name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(sources)
    add_library(${name} STATIC ${sources})
    target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(${name} PUBLIC ${ARGN})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(${name} INTERFACE ${ARGN})
  endif()
endfunction()

# gwrl_test_suite(NAME DEPS...): one GoogleTest executable from tests/<NAME>/*.cpp.
function(gwrl_test_suite name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${name} ${sources})
  target_link_libraries(test_${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  target_include_directories(test_${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(test_${name} PRIVATE
    GWRL_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GWRL_BINARY="$<TARGET_FILE:gwrl>")
  add_dependencies(test_${name} gwrl)  # CLI tests run the built binary
  gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "GWRL_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
endfunction()
