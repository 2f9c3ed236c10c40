# Decides which backends are compiled in and adds their sources to the core library.
#
# x86-64: the SSE4.1, AVX2 and AVX-512 files are compiled with their own -m flags; everything else
# stays generic x86-64, so one binary runs on any x86-64 CPU and picks what the CPU has at run
# time. avx512 (F, BW, VL and VNNI) has a port of `segment` only, the one stage whose work per
# frame fills 512-bit registers (two kernels: the bounds one and the dense one of byte products);
# it is compiled in wherever the compiler takes those flags.
# ARM: NEON is part of the target ABI (armhf preset: -mfpu=neon; AArch64: always there).
set(LANDSIGHT_HAVE_SSE41 OFF)
set(LANDSIGHT_HAVE_AVX2 OFF)
set(LANDSIGHT_HAVE_AVX512 OFF)
set(LANDSIGHT_HAVE_NEON OFF)
set(LANDSIGHT_HAVE_OPENCL OFF)

set(_arch "${CMAKE_SYSTEM_PROCESSOR}")
if(NOT LANDSIGHT_WITH_SIMD STREQUAL "OFF")
  if(_arch MATCHES "^(x86_64|AMD64|amd64)$")
    set(LANDSIGHT_HAVE_SSE41 ON)
    set(LANDSIGHT_HAVE_AVX2 ON)
    include(CheckCXXCompilerFlag)
    check_cxx_compiler_flag("-mavx512f -mavx512bw -mavx512vl -mavx512vnni" LANDSIGHT_AVX512_FLAGS_WORK)
    if(LANDSIGHT_AVX512_FLAGS_WORK)
      set(LANDSIGHT_HAVE_AVX512 ON)
    endif()
  elseif(_arch MATCHES "^(aarch64|arm64)$")
    set(LANDSIGHT_HAVE_NEON ON)
  elseif(_arch MATCHES "^arm")
    include(CheckCXXSourceCompiles)
    check_cxx_source_compiles("#include <arm_neon.h>
      int main() { uint8x16_t v = vdupq_n_u8(1); return vgetq_lane_u8(v, 0) - 1; }" LANDSIGHT_NEON_COMPILES)
    if(LANDSIGHT_NEON_COMPILES)
      set(LANDSIGHT_HAVE_NEON ON)
    endif()
  endif()
  if(LANDSIGHT_WITH_SIMD STREQUAL "ON" AND NOT (LANDSIGHT_HAVE_SSE41 OR LANDSIGHT_HAVE_NEON))
    message(FATAL_ERROR "LANDSIGHT_WITH_SIMD=ON but no SIMD backend exists for '${_arch}'")
  endif()
endif()

if(NOT LANDSIGHT_WITH_OPENCL STREQUAL "OFF")
  find_package(OpenCL QUIET)
  find_path(LANDSIGHT_OPENCL_HPP CL/opencl.hpp)
  if(OpenCL_FOUND AND LANDSIGHT_OPENCL_HPP)
    set(LANDSIGHT_HAVE_OPENCL ON)
  elseif(LANDSIGHT_WITH_OPENCL STREQUAL "ON")
    message(FATAL_ERROR "LANDSIGHT_WITH_OPENCL=ON but the OpenCL ICD loader or CL/opencl.hpp was "
                        "not found (run scripts/install-deps.sh)")
  endif()
endif()

message(STATUS "landsight backends: sse41=${LANDSIGHT_HAVE_SSE41} avx2=${LANDSIGHT_HAVE_AVX2} avx512=${LANDSIGHT_HAVE_AVX512} neon=${LANDSIGHT_HAVE_NEON} opencl=${LANDSIGHT_HAVE_OPENCL} opencv=${LANDSIGHT_HAVE_OPENCV}")

function(landsight_add_backends target)
  if(LANDSIGHT_HAVE_SSE41)
    target_sources(${target} PRIVATE backends/simd/fast_sse41.cpp)
    set_source_files_properties(backends/simd/fast_sse41.cpp PROPERTIES COMPILE_OPTIONS "-msse4.1")
    target_sources(${target} PRIVATE backends/simd/segment_sse41.cpp)
    set_source_files_properties(backends/simd/segment_sse41.cpp PROPERTIES COMPILE_OPTIONS "-msse4.1")
    target_sources(${target} PRIVATE backends/simd/lk_sse41.cpp)
    set_source_files_properties(backends/simd/lk_sse41.cpp PROPERTIES COMPILE_OPTIONS "-msse4.1")
    # One instantiation each of the kernels written once in simd/texton_x86.h and fit_x86.h.
    target_sources(${target} PRIVATE backends/simd/texton_sse41.cpp backends/simd/fit_sse41.cpp)
    set_source_files_properties(backends/simd/texton_sse41.cpp backends/simd/fit_sse41.cpp
                                PROPERTIES COMPILE_OPTIONS "-msse4.1")
  endif()
  if(LANDSIGHT_HAVE_AVX2)
    target_sources(${target} PRIVATE backends/simd/fast_avx2.cpp)
    set_source_files_properties(backends/simd/fast_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
    target_sources(${target} PRIVATE backends/simd/segment_avx2.cpp)
    set_source_files_properties(backends/simd/segment_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
    target_sources(${target} PRIVATE backends/simd/lk_avx2.cpp)
    set_source_files_properties(backends/simd/lk_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2")
    # One instantiation each of the kernels written once in simd/texton_x86.h and fit_x86.h.
    target_sources(${target} PRIVATE backends/simd/texton_avx2.cpp backends/simd/fit_avx2.cpp)
    set_source_files_properties(backends/simd/texton_avx2.cpp backends/simd/fit_avx2.cpp
                                PROPERTIES COMPILE_OPTIONS "-mavx2")
  endif()
  if(LANDSIGHT_HAVE_AVX512)
    target_sources(${target} PRIVATE backends/simd/segment_avx512.cpp backends/simd/segment_avx512_dense.cpp)
    set_source_files_properties(backends/simd/segment_avx512.cpp backends/simd/segment_avx512_dense.cpp PROPERTIES COMPILE_OPTIONS
                                "-mavx512f;-mavx512bw;-mavx512vl;-mavx512vnni")
  endif()
  if(LANDSIGHT_HAVE_NEON)
    target_sources(${target} PRIVATE backends/simd/fast_neon.cpp)
    target_sources(${target} PRIVATE backends/simd/segment_neon.cpp)
    target_sources(${target} PRIVATE backends/simd/lk_neon.cpp)
    target_sources(${target} PRIVATE backends/simd/texton_neon.cpp backends/simd/fit_neon.cpp)
  endif()
  if(LANDSIGHT_HAVE_OPENCL)
    target_sources(${target} PRIVATE
      backends/opencl/opencl_runtime.cpp
      backends/opencl/fast_opencl.cpp
      backends/opencl/lk_opencl.cpp
      backends/opencl/fit_opencl.cpp
      backends/opencl/flow_resident.cpp
      backends/opencl/texton_opencl.cpp
      backends/opencl/segment_opencl.cpp)
    target_compile_definitions(${target} PRIVATE
      CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS)
    target_link_libraries(${target} PUBLIC OpenCL::OpenCL)
  endif()
endfunction()
