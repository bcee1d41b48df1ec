cmake_minimum_required(VERSION 3.25)
project(travd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
# -O2 is the shipped optimisation level; NDEBUG stays off so contract asserts run in tests.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g")

option(TRAVD_BUILD_TESTS "Build the test suite" ON)
option(TRAVD_BUILD_BENCH "Build the benchmarks" ON)

include(cmake/TravdTarget.cmake)
include(cmake/TravdVersion.cmake)

# libFuzzer targets (tests/fuzz, README "Fuzzing"): clang, with the sanitizers
# of TRAVD_SANITIZE.
option(TRAVD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(TRAVD_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TRAVD_FUZZ needs clang (CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

if(TRAVD_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  include(CTest)
  include(Catch)
endif()

# Real Kinect v1 data (TUM freiburg1_xyz) beside the checkout, never copied
# into it; the tests and benchmarks that use it say "skipped" when it is absent.
set(TRAVD_TUM_FR1_XYZ_DIR "${PROJECT_SOURCE_DIR}/../shared/data/tum_fr1_xyz" CACHE PATH
  "TUM RGB-D freiburg1_xyz (depth, groundtruth, accelerometer_kinect)")

# Everything install() names without a component is the package's "travd"
# component (packaging/Packaging.cmake).
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME travd)
add_subdirectory(src)
add_subdirectory(tools)
include(packaging/Packaging.cmake)
if(TRAVD_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(TRAVD_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(TRAVD_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
