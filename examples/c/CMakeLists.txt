# The C example: plain C99 against include/landsight/landsight.h and landsight_c. C is enabled
# here only, for this program (the rest of the project is C++).
enable_language(C)
add_executable(flow_and_land flow_and_land.c)
set_target_properties(flow_and_land PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(flow_and_land PRIVATE -Wall -Wextra -pedantic)
if(LANDSIGHT_WERROR)
  target_compile_options(flow_and_land PRIVATE -Werror)
endif()
# C's math library (NAN, isnan are macros, but the C runtime may still want libm); the C++ runtime
# comes with landsight_c (CMake links a C program that uses a C++ static library with the C++
# driver).
target_link_libraries(flow_and_land PRIVATE landsight_c m)
