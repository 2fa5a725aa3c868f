# services/trajectory: cdpr-trajectory, motion programs / move-to / teleop / stops -> PlatformSetpoint.
# The service logic is the library cdpr::trajectory_service (src/ + include/); main.cpp only parses
# the command line.
if(NOT TARGET cdpr::runtime_service)
  return()
endif()

cdpr_library(trajectory_service SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::core_trajectory cdpr::core_control cdpr::core_estimation cdpr::runtime_service
                  cdpr::runtime_config spdlog::spdlog CLI11::CLI11 nlohmann_json::nlohmann_json)

cdpr_executable(cdpr-trajectory SOURCES main.cpp DEPS cdpr::trajectory_service)
