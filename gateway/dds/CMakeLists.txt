# cdpr::gateway_dds: the DDS side of cdpr-gateway (DdsCellBridge behind cdpr::gateway::CellBridge).
# Kept out of cdpr::gateway so that the gateway core and its tests build without DDS.
cdpr_library(gateway_dds SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::gateway cdpr::runtime_service cdpr::runtime_config cdpr::runtime_calibration cdpr::core_trajectory
                  spdlog::spdlog Threads::Threads
             PRIVATE_DEPS CLI11::CLI11)
