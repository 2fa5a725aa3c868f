# services/safety: cdpr-safety, the supervision of the cell around cdpr::SafetyStateMachine
# (services/core safety). The service logic is the library cdpr::safety_service (src/ + include/);
# main.cpp only parses the command line.
if(NOT TARGET cdpr::runtime_service)
  return()
endif()

cdpr_library(safety_service SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::core_safety cdpr::runtime_service cdpr::runtime_config spdlog::spdlog CLI11::CLI11)

cdpr_executable(cdpr-safety SOURCES main.cpp DEPS cdpr::safety_service)
