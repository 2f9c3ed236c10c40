# landsight_embed_files(<name> <output.cpp> <files...>)
# Embeds text files (OpenCL kernels, presets) into the library at build time. The generated
# source defines a table of {path, contents, sha256} read through src/core/embedded_files.h.
# It is regenerated whenever one of the files changes.
function(landsight_embed_files name output)
  set(inputs)
  foreach(f ${ARGN})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  endforeach()
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DNAME=${name} -DOUTPUT=${output} -DBASE=${CMAKE_CURRENT_SOURCE_DIR}
            "-DFILES=${ARGN}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_script.cmake
    DEPENDS ${inputs} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_script.cmake
    COMMENT "Embedding ${name}"
    VERBATIM)
endfunction()
