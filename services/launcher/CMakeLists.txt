# services/launcher: cdpr-launch, the native launcher of a cell behind deploy/run (start the
# services of service_plan(), run a program, write the report, stop everything).
if(NOT TARGET cdpr::runtime_launch OR NOT TARGET cdpr::runtime_service OR NOT TARGET cdpr::sim_service)
  return()
endif()

cdpr_library(launcher SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::core_trajectory cdpr::core_control cdpr::sim_service cdpr::runtime_service cdpr::runtime_launch cdpr::runtime_config
                  spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(cdpr_launcher PRIVATE CDPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

cdpr_executable(cdpr-launch SOURCES main.cpp DEPS cdpr::launcher)
