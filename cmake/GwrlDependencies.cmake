# Finds the Debian packages gwrl builds on; a missing one stops configuration with the
# package to install.
find_package(PkgConfig QUIET)

macro(gwrl_require found package)
  if(NOT ${found})
    message(FATAL_ERROR "gwrl needs the Debian package '${package}': apt-get install ${package}")
  endif()
endmacro()

find_package(Eigen3 3.4 QUIET NO_MODULE)
gwrl_require(Eigen3_FOUND libeigen3-dev)

find_package(nlohmann_json 3.10 QUIET)
gwrl_require(nlohmann_json_FOUND nlohmann-json3-dev)

find_package(Threads REQUIRED)
find_package(OpenMP QUIET COMPONENTS CXX)
gwrl_require(OpenMP_CXX_FOUND "libgomp1 (part of g++)")

# SQLite: Debian ships a static archive; link it in.
find_path(SQLITE3_INCLUDE_DIR sqlite3.h)
find_library(SQLITE3_STATIC_LIBRARY NAMES libsqlite3.a)
gwrl_require(SQLITE3_STATIC_LIBRARY libsqlite3-dev)
add_library(gwrl_sqlite3 INTERFACE)
target_include_directories(gwrl_sqlite3 INTERFACE ${SQLITE3_INCLUDE_DIR})
target_link_libraries(gwrl_sqlite3 INTERFACE ${SQLITE3_STATIC_LIBRARY} ${CMAKE_DL_LIBS} m
                                             Threads::Threads)

# stb_image_write: header in /usr/include/stb, implementation in the static libstb.a.
find_path(STB_INCLUDE_DIR stb_image_write.h PATH_SUFFIXES stb)
find_library(STB_STATIC_LIBRARY NAMES libstb.a)
if(NOT STB_INCLUDE_DIR OR NOT STB_STATIC_LIBRARY)
  gwrl_require(FALSE libstb-dev)
endif()
add_library(gwrl_stb INTERFACE)
target_include_directories(gwrl_stb INTERFACE ${STB_INCLUDE_DIR})
target_link_libraries(gwrl_stb INTERFACE ${STB_STATIC_LIBRARY} m)

# cpp-httplib: Debian ships only a shared library (built with OpenSSL, zlib and brotli);
# the header must see the same feature macros as the library was built with.
if(PkgConfig_FOUND)
  pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
endif()
gwrl_require(HTTPLIB_FOUND libcpp-httplib-dev)
