# cpp-httplib, header-only, from Debian's source package `cpp-httplib`: Debian's binary
# package splits the header and puts the code in a shared library built with OpenSSL, zlib
# and brotli, which a static gwrl cannot link. Defines the target gwrl_httplib and sets
# GWRL_HTTPLIB_HEADER_ONLY; README "Dependencies and linking" says why.
#
# The source package is fetched with `apt-get source` (needs a deb-src entry: tools/setup.sh
# adds one as root) into <build>/_deps/cpp-httplib and reused from there, offline too. Trust
# chain: the Sources index is authenticated by the signed Release file; every fetched file
# is checked here against the SHA-256 that index gives, and dpkg-source checks the tarballs
# against the .dsc before applying Debian's patches (e.g. its CVE fixes).

set(GWRL_HTTPLIB_CACHE ${CMAKE_BINARY_DIR}/_deps/cpp-httplib)

# Reads `apt-get source --print-uris` (run in an empty directory, else apt lists nothing
# for files already there) into <out>_FILES (names) and <out>_SHA256_<name> (digests).
function(gwrl_httplib_index out)
  set(probe ${GWRL_HTTPLIB_CACHE}/probe)
  file(REMOVE_RECURSE ${probe})
  file(MAKE_DIRECTORY ${probe})
  execute_process(COMMAND apt-get source --print-uris -qq cpp-httplib WORKING_DIRECTORY ${probe}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE uris ERROR_VARIABLE err)
  file(REMOVE_RECURSE ${probe})
  set(files "")
  if(rc EQUAL 0)
    string(REGEX MATCHALL "'[^']+' [^ \n]+ [0-9]+ SHA256:[0-9a-f]+" lines "${uris}")
    foreach(line IN LISTS lines)
      string(REGEX REPLACE "^'[^']+' ([^ ]+) [0-9]+ SHA256:([0-9a-f]+)$" "\\1;\\2" entry "${line}")
      list(GET entry 0 name)
      list(GET entry 1 digest)
      list(APPEND files ${name})
      set(${out}_SHA256_${name} ${digest} PARENT_SCOPE)
    endforeach()
  else()
    string(REGEX MATCH "E: [^\n]*" err "${err}")
    set(${out}_ERROR "${err}" PARENT_SCOPE)
  endif()
  set(${out}_FILES ${files} PARENT_SCOPE)
endfunction()

# True in <out> when every file of the index is in <dir> with the SHA-256 the index gives.
function(gwrl_httplib_verify out dir index)
  set(ok TRUE)
  if(NOT ${index}_FILES)
    set(ok FALSE)
  endif()
  foreach(name IN LISTS ${index}_FILES)
    set(digest "")
    if(EXISTS ${dir}/${name})
      file(SHA256 ${dir}/${name} digest)
    endif()
    if(NOT digest STREQUAL "${${index}_SHA256_${name}}")
      set(ok FALSE)
    endif()
  endforeach()
  set(${out} ${ok} PARENT_SCOPE)
endfunction()

# Downloads, verifies and unpacks the source package; leaves httplib.h in <cache>/include and
# its digest in <cache>/httplib.h.sha256. On failure <out> holds why.
function(gwrl_httplib_fetch out index)
  set(download ${GWRL_HTTPLIB_CACHE}/download)
  set(tree ${download}/tree)  # inside download/, where dpkg-source also wants the tarballs
  file(REMOVE_RECURSE ${download} ${GWRL_HTTPLIB_CACHE}/include)
  file(MAKE_DIRECTORY ${download})
  message(STATUS "Fetching Debian's cpp-httplib source package")
  execute_process(COMMAND apt-get source --download-only -qq cpp-httplib
                  WORKING_DIRECTORY ${download} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    string(REGEX MATCH "E: [^\n]*" err "${err}")
    set(${out} "apt-get source: ${err}" PARENT_SCOPE)
    return()
  endif()
  gwrl_httplib_verify(verified ${download} ${index})
  list(FILTER ${index}_FILES INCLUDE REGEX "\\.dsc$")
  if(NOT verified OR NOT ${index}_FILES)
    set(${out} "the downloaded files do not match the Sources index" PARENT_SCOPE)
    return()
  endif()
  execute_process(COMMAND dpkg-source --require-strong-checksums -x ${${index}_FILES} ${tree}
                  WORKING_DIRECTORY ${download} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT EXISTS ${tree}/httplib.h)
    string(REGEX MATCH "dpkg-source: error: [^\n]*" err "${err}")
    set(${out} "dpkg-source -x failed (is dpkg-dev installed?) ${err}" PARENT_SCOPE)
    return()
  endif()
  file(COPY ${tree}/httplib.h DESTINATION ${GWRL_HTTPLIB_CACHE}/include)
  file(REMOVE_RECURSE ${tree})
  file(SHA256 ${GWRL_HTTPLIB_CACHE}/include/httplib.h digest)
  file(WRITE ${GWRL_HTTPLIB_CACHE}/httplib.h.sha256 "${digest}\n")
  set(${out} "" PARENT_SCOPE)
endfunction()

# True in <out> when the cached header is the one the fetch unpacked.
function(gwrl_httplib_cached out)
  set(header ${GWRL_HTTPLIB_CACHE}/include/httplib.h)
  set(ok FALSE)
  if(EXISTS ${header} AND EXISTS ${GWRL_HTTPLIB_CACHE}/httplib.h.sha256)
    file(SHA256 ${header} digest)
    file(STRINGS ${GWRL_HTTPLIB_CACHE}/httplib.h.sha256 stamp LIMIT_COUNT 1)
    if(digest STREQUAL stamp)
      set(ok TRUE)
    endif()
  endif()
  set(${out} ${ok} PARENT_SCOPE)
endfunction()

# Sets <out> to "" when <cache>/include/httplib.h is ready, else to why it is not. The cache
# is kept while it matches what apt would fetch now (a newer Debian revision replaces it) and
# used as it is when apt knows no source package (offline without package lists).
function(gwrl_httplib_from_source out)
  gwrl_httplib_index(index)
  gwrl_httplib_cached(cached)
  if(NOT index_FILES)
    if(cached)
      set(${out} "" PARENT_SCOPE)
    else()
      set(${out} "apt-get source: ${index_ERROR}" PARENT_SCOPE)
    endif()
    return()
  endif()
  gwrl_httplib_verify(current ${GWRL_HTTPLIB_CACHE}/download index)
  if(cached AND current)
    set(${out} "" PARENT_SCOPE)
    return()
  endif()
  gwrl_httplib_fetch(why index)
  set(${out} "${why}" PARENT_SCOPE)
endfunction()

add_library(gwrl_httplib INTERFACE)
set(GWRL_HTTPLIB_HEADER_ONLY FALSE)
if(GWRL_STATIC)
  gwrl_httplib_from_source(why)
  if(why STREQUAL "")
    set(GWRL_HTTPLIB_HEADER_ONLY TRUE)
  else()
    message(NOTICE "gwrl: cpp-httplib's source package is unavailable (${why}); linking "
                   "the shared libcpp-httplib, so gwrl is not a static binary")
  endif()
endif()

if(GWRL_HTTPLIB_HEADER_ONLY)
  # Without CPPHTTPLIB_OPENSSL_SUPPORT / _ZLIB_SUPPORT / _BROTLI_SUPPORT: no TLS and no
  # compression, which gwrl's local dashboard does not need.
  target_include_directories(gwrl_httplib SYSTEM INTERFACE ${GWRL_HTTPLIB_CACHE}/include)
  target_link_libraries(gwrl_httplib INTERFACE Threads::Threads)
else()
  # Debian's split header must see the feature macros its shared library was built with,
  # which its pkg-config file carries.
  if(PkgConfig_FOUND)
    pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
  endif()
  gwrl_require(HTTPLIB_FOUND libcpp-httplib-dev)
  target_link_libraries(gwrl_httplib INTERFACE PkgConfig::HTTPLIB)
endif()
