# A project outside landsight that uses an installed landsight:
#   cmake -S examples/cmake-consumer -B build-consumer -DCMAKE_PREFIX_PATH=<install prefix>
#   cmake --build build-consumer && build-consumer/landsight_consumer
cmake_minimum_required(VERSION 3.25)
project(landsight_consumer LANGUAGES CXX)

find_package(landsight 0.1 REQUIRED)
message(STATUS "landsight ${landsight_VERSION}, backends compiled in: ${landsight_BACKENDS}")

add_executable(landsight_consumer main.cpp)
# C++20, the include directories and the link dependencies (Eigen, OpenCL) come with the target.
target_link_libraries(landsight_consumer PRIVATE landsight::landsight)
target_compile_options(landsight_consumer PRIVATE -Wall -Wextra -Wpedantic -Werror)
