# services/recorder: MCAP recording.
#   cdpr::mcap             a small MCAP writer + streaming reader (mcap/), pure C++ with zstd and lz4
#                          chunk compression, no DDS, no protobuf
#   cdpr::recorder_service cdpr-recorder's logic (src/ + include/cdpr/recorder/): DDS sample ->
#                          Protobuf (idl/proto/recording.proto) -> rotating MCAP files
#   cdpr-recorder          the service executable (main.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
cdpr_library(mcap SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/mcap/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/mcap/include
             PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4)

if(NOT TARGET cdpr::runtime_service)
  return()
endif()

cdpr_library(recorder_service SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::mcap cdpr::proto cdpr::foxglove_scene cdpr::runtime_service cdpr::runtime_config
                  spdlog::spdlog CLI11::CLI11)

cdpr_executable(cdpr-recorder SOURCES main.cpp DEPS cdpr::recorder_service)
