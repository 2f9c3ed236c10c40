# The board bundle of a cross build: `cmake --build --preset armhf --target bundle` makes
# landsight-<version>-<board>.tar.gz in the build folder (scripts/make-bundle.sh says what is in
# it). Only in cross builds with the target sysroot: the libraries of the bundle come from it.
set(LANDSIGHT_BOARD "${CMAKE_SYSTEM_PROCESSOR}" CACHE STRING
    "Board name in the bundle's file name (landsight-<version>-<board>.tar.gz)")
if(CMAKE_CROSSCOMPILING AND LANDSIGHT_HAVE_SYSROOT AND TARGET landsight AND TARGET landsight_bench)
  # The binaries find the bundle's lib/ wherever it is unpacked. DT_RPATH (not RUNPATH) so that
  # the libraries' own dependencies (GDAL behind imgcodecs, ...) are found there too.
  foreach(t IN ITEMS landsight landsight_bench)
    # Exactly that: not the sysroot's folders CMake would add (qemu finds those through -L).
    set_target_properties(${t} PROPERTIES BUILD_WITH_INSTALL_RPATH ON INSTALL_RPATH "\$ORIGIN/../lib")
    target_link_options(${t} PRIVATE "LINKER:--disable-new-dtags")
  endforeach()
  set(_frames "")
  foreach(f IN ITEMS 00700.png 00701.png)
    if(EXISTS "${LANDSIGHT_SHARED_DATA}/ris-downward/frames/${f}")
      list(APPEND _frames "${LANDSIGHT_SHARED_DATA}/ris-downward/frames/${f}")
    endif()
  endforeach()
  list(LENGTH _frames _n)
  if(NOT _n EQUAL 2)
    # Without them the benchmark renders its noise texture (and says so in its context).
    message(STATUS "landsight bundle: no sample frames (${LANDSIGHT_SHARED_DATA}/ris-downward absent)")
    set(_frames "")
  endif()
  string(REPLACE ";" ":" _frames "${_frames}")
  set(_name landsight-${PROJECT_VERSION}-${LANDSIGHT_BOARD})
  string(REPLACE ";" ":" _libdirs "${LANDSIGHT_SYSROOT_LIBRARY_DIRS}")
  add_custom_command(
    OUTPUT ${CMAKE_BINARY_DIR}/${_name}.tar.gz
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/make-bundle.sh ${CMAKE_BINARY_DIR}/${_name}.tar.gz
            ${_name} ${LANDSIGHT_BOARD} "${_libdirs}" "${_frames}"
            ${PROJECT_SOURCE_DIR}/scripts/bundle/run-bench.sh
            $<TARGET_FILE:landsight> $<TARGET_FILE:landsight_bench>
    DEPENDS landsight landsight_bench ${PROJECT_SOURCE_DIR}/scripts/make-bundle.sh
            ${PROJECT_SOURCE_DIR}/scripts/bundle/run-bench.sh
    COMMENT "Board bundle ${_name}.tar.gz"
    VERBATIM)
  add_custom_target(bundle DEPENDS ${CMAKE_BINARY_DIR}/${_name}.tar.gz)
endif()
