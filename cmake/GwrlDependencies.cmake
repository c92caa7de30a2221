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

include(GwrlHttplib)

# A fully static gwrl (glibc, libstdc++, libgcc, libgomp, SQLite, stb, header-only
# cpp-httplib) when cpp-httplib's source package was had and a static OpenMP program links.
set(GWRL_STATIC_LINK FALSE)
if(GWRL_STATIC AND GWRL_HTTPLIB_HEADER_ONLY)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS ${OpenMP_CXX_FLAGS})
  set(CMAKE_REQUIRED_LINK_OPTIONS -static ${OpenMP_CXX_FLAGS} -pthread)
  check_cxx_source_compiles("
    #include <omp.h>
    #include <thread>
    int main() { int n = 0; std::thread t([&] { n = omp_get_max_threads(); }); t.join(); return n < 1; }"
    GWRL_STATIC_OPENMP_LINKS)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(GWRL_STATIC_OPENMP_LINKS)
    set(GWRL_STATIC_LINK TRUE)
    # FindOpenMP names libgomp.so by its path, which -static cannot link; with -fopenmp on
    # the link line the compiler driver picks libgomp.so, or libgomp.a under -static.
    set_property(TARGET OpenMP::OpenMP_CXX PROPERTY INTERFACE_LINK_LIBRARIES
                 ${OpenMP_CXX_FLAGS} Threads::Threads)
  else()
    message(NOTICE "gwrl: a static OpenMP program does not link here (libc6-dev, g++?); "
                   "linking gwrl dynamically")
  endif()
endif()
