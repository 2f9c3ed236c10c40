# Install rules: `cmake --install build --prefix P` gives
#   P/lib/liblandsight.a                      the core library, every compiled-in backend inside
#   P/include/landsight/*.h                   the public headers and the generated config.h
#   P/lib/cmake/landsight/                    find_package(landsight): landsight::landsight
#   P/lib/pkgconfig/landsight.pc              pkg-config --cflags --libs landsight
#
# The backends (SIMD and OpenCL sources, embedded kernels) are compiled into landsight_core
# itself (cmake/backends.cmake adds their sources to it), so the one archive is the whole
# library; its link dependencies (Eigen, and OpenCL when compiled in) travel in the exported
# targets file and in landsight.pc.
#
# Not installed: landsight_presets (its header is src/io/preset_file.h, a private header; it
# becomes installable once that interface moves under include/landsight), the OpenCV-based
# libraries behind the command (landsight_io, _synth, _eval) and the test and benchmark targets.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(LANDSIGHT_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/landsight)

# Installs library `target` and puts it in the package as landsight::<export_name>. Its headers
# are installed by their own install(FILES|DIRECTORY) rule. Its link dependencies must be
# targets of this package or found by landsightConfig.cmake.in (find_dependency).
function(landsight_install_library target export_name)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
  install(TARGETS ${target} EXPORT landsightTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# The installed libraries, one line each.
landsight_install_library(landsight_core landsight)

install(DIRECTORY include/landsight DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(FILES ${LANDSIGHT_GENERATED_DIR}/landsight/config.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/landsight)

# The backends compiled in, for the package's variables (landsight_BACKENDS) and its dependencies.
set(LANDSIGHT_COMPILED_BACKENDS scalar)
foreach(_b SSE41 AVX2 NEON OPENCL)
  if(LANDSIGHT_HAVE_${_b})
    string(TOLOWER ${_b} _name)
    list(APPEND LANDSIGHT_COMPILED_BACKENDS ${_name})
  endif()
endforeach()

# CMake package.
install(EXPORT landsightTargets NAMESPACE landsight:: FILE landsightTargets.cmake
        DESTINATION ${LANDSIGHT_INSTALL_CMAKEDIR})
configure_package_config_file(cmake/landsightConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/landsightConfig.cmake
  INSTALL_DESTINATION ${LANDSIGHT_INSTALL_CMAKEDIR})
# SameMajorVersion: a request for 0.1 takes any 0.x at least 0.1, and never 1.0. AnyNewerVersion
# would also accept a 1.0 or 2.0 whose interface changed under the caller; the major version is
# where incompatible changes go.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/landsightConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/landsightConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/landsightConfigVersion.cmake
        DESTINATION ${LANDSIGHT_INSTALL_CMAKEDIR})

# pkg-config. The prefix is found from the .pc file's own place (${pcfiledir}), so the file stays
# right for `cmake --install --prefix P` wherever P is, not only for CMAKE_INSTALL_PREFIX.
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  message(FATAL_ERROR "landsight.pc needs CMAKE_INSTALL_LIBDIR relative to the prefix, not '${CMAKE_INSTALL_LIBDIR}'")
endif()
file(RELATIVE_PATH LANDSIGHT_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
string(REGEX REPLACE "/$" "" LANDSIGHT_PC_TO_PREFIX "${LANDSIGHT_PC_TO_PREFIX}")
# A static library: what it links must be on the consumer's link line too, so the dependencies
# are Requires (not Requires.private) and plain `pkg-config --libs` is enough.
set(LANDSIGHT_PC_REQUIRES "eigen3 >= 3.3")
if(LANDSIGHT_HAVE_OPENCL)
  string(APPEND LANDSIGHT_PC_REQUIRES ", OpenCL")
endif()
string(REPLACE ";" " " LANDSIGHT_PC_BACKENDS "${LANDSIGHT_COMPILED_BACKENDS}")
configure_file(cmake/landsight.pc.in ${CMAKE_CURRENT_BINARY_DIR}/landsight.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/landsight.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
