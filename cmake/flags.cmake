# Warning flags, applied per target.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _build_type_upper)
function(landsight_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(LANDSIGHT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
