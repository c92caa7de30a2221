# gwrl_embed_directory(TARGET DIR): compiles every file under DIR into TARGET as byte arrays
# with their MIME types (see src/server/web_assets.h), so the binary serves the dashboard
# without any files next to it. The generated .cpp is rebuilt whenever a file under DIR
# changes; a new or removed file re-runs the configure step through CONFIGURE_DEPENDS.
set(GWRL_EMBED_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/GwrlEmbedGenerate.cmake)

function(gwrl_embed_directory target dir)
  file(GLOB_RECURSE files CONFIGURE_DEPENDS LIST_DIRECTORIES false ${dir}/*)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/${target}_web_assets.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DEMBED_DIR=${dir} -DEMBED_OUT=${out} -P ${GWRL_EMBED_SCRIPT}
    DEPENDS ${files} ${GWRL_EMBED_SCRIPT}
    COMMENT "Embedding ${dir} into ${target}"
    VERBATIM)
  target_sources(${target} PRIVATE ${out})
endfunction()
