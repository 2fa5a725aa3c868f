# services/estimation: cdpr-estimation, payload mass / centre of mass and forward kinematics from
# the drive state and the force sensors. The service logic is the library cdpr::estimation_service
# (src/ + include/); main.cpp only parses the command line.
if(NOT TARGET cdpr::runtime_service)
  return()
endif()

cdpr_library(estimation_service SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::core_estimation cdpr::runtime_service cdpr::runtime_config spdlog::spdlog CLI11::CLI11)

cdpr_executable(cdpr-estimation SOURCES main.cpp DEPS cdpr::estimation_service)
