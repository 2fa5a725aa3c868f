# services/sim: cdpr-sim, the digital twin of the cell hardware. The service logic is the library
# cdpr::sim_service (src/ + include/) so that tests reach it; main.cpp only parses the command line.
if(NOT TARGET cdpr::runtime_service)
  return()
endif()

cdpr_library(sim_service SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::core_plant cdpr::runtime_service cdpr::runtime_config spdlog::spdlog CLI11::CLI11)

cdpr_executable(cdpr-sim SOURCES main.cpp DEPS cdpr::sim_service)
