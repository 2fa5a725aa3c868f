cmake_minimum_required(VERSION 3.25)
project(cdpr VERSION 0.1.0 DESCRIPTION "Control software for cable-driven parallel robots" LANGUAGES C CXX)

# The product alone by default (deploy/run): deploy/test turns the tests on, deploy/bench the benchmarks.
option(BUILD_TESTING "Build the unit, integration and fault tests" OFF)
option(CDPR_BUILD_BENCHMARKS "Build the Google Benchmark executables" OFF)
option(CDPR_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(CDPR_ASSERTIONS "Keep assert() and Eigen's checks (incl. the malloc guard) in optimised builds" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(CDPR_ASSERTIONS)
  add_compile_options(-UNDEBUG)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(CdprTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Protobuf REQUIRED)
find_package(CycloneDDS REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)

if(BUILD_TESTING)
  include(CTest)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(CDPR_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

add_subdirectory(idl)
add_subdirectory(services)
cdpr_add_subdirectory_if_present(gateway)
cdpr_add_subdirectory_if_present(hmi)
if(BUILD_TESTING OR CDPR_BUILD_BENCHMARKS)
  add_subdirectory(tests)
endif()

# cmake --install, find_package(cdpr), cpack -G DEB (docs/install.md).
include(CdprInstall)
