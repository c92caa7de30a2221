# gwrl_embed_directory(TARGET DIR [HEADER h NAMESPACE ns TYPE t FUNCTION f]): compiles every
# file under DIR into TARGET as byte arrays with their MIME types, returned by `ns::f()` as a
# span of `t` {path, data, size, mime} declared in header `h`. The defaults are the
# dashboard's (web/, see src/server/web_assets.h); assets/ goes into gwrl_envs
# (src/envs/assets.h). So the binary needs no files next to it. The generated .cpp is rebuilt
# whenever a file under DIR changes; a new or removed file re-runs the configure step through
# CONFIGURE_DEPENDS.
set(GWRL_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/GwrlEmbedGenerate.cmake)

function(gwrl_embed_directory target dir)
  cmake_parse_arguments(EMBED "" "HEADER;NAMESPACE;TYPE;FUNCTION" "" ${ARGN})
  if(NOT EMBED_HEADER)
    set(EMBED_HEADER server/web_assets.h)
  endif()
  if(NOT EMBED_NAMESPACE)
    set(EMBED_NAMESPACE gwrl::server)
  endif()
  if(NOT EMBED_TYPE)
    set(EMBED_TYPE WebAsset)
  endif()
  if(NOT EMBED_FUNCTION)
    set(EMBED_FUNCTION web_assets)
  endif()
  file(GLOB_RECURSE files CONFIGURE_DEPENDS LIST_DIRECTORIES false ${dir}/*)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${target}_${EMBED_FUNCTION}.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DEMBED_DIR=${dir} -DEMBED_OUT=${out} -DEMBED_HEADER=${EMBED_HEADER}
            -DEMBED_NAMESPACE=${EMBED_NAMESPACE} -DEMBED_TYPE=${EMBED_TYPE}
            -DEMBED_FUNCTION=${EMBED_FUNCTION} -P ${GWRL_EMBED_SCRIPT}
    DEPENDS ${files} ${GWRL_EMBED_SCRIPT}
    COMMENT "Embedding ${dir} into ${target}"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()
