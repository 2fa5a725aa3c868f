# services/control: cdpr-control, the real-time loop around cdpr::ControlCycle. The service logic is
# the library cdpr::control_service (src/ + include/); main.cpp only parses the command line.
if(NOT TARGET cdpr::runtime_service)
  return()
endif()

cdpr_library(control_service SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::core_control cdpr::core_estimation cdpr::runtime_service cdpr::runtime_config
                  spdlog::spdlog CLI11::CLI11)

cdpr_executable(cdpr-control SOURCES main.cpp DEPS cdpr::control_service)
