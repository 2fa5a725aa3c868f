# cdpr-gateway: HTTP for the HMI files and the Foxglove WebSocket protocol with Protobuf channels.
# The cell side plugs in behind cdpr::gateway::CellBridge (include/cdpr/gateway/cell_bridge.hpp).
# HTTPS / WSS: Boost.Beast's SSL streams over OpenSSL (Debian libssl-dev).
find_package(OpenSSL REQUIRED)
cdpr_library(gateway SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::proto cdpr::foxglove_scene spdlog::spdlog Threads::Threads
             PRIVATE_DEPS Boost::headers nlohmann_json::nlohmann_json CLI11::CLI11 OpenSSL::SSL OpenSSL::Crypto)
# Beast's string_view is std::string_view everywhere the gateway (and its tests) use Beast.
target_compile_definitions(cdpr_gateway PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW)

# The DDS bridge (gateway/dds) when the runtime's DDS layer is built; else the gateway has no cell.
if(TARGET cdpr::runtime_service AND TARGET cdpr::core_trajectory)
  add_subdirectory(dds)
  cdpr_executable(cdpr-gateway SOURCES app/main.cpp DEPS cdpr::gateway_dds)
  target_compile_definitions(cdpr-gateway PRIVATE CDPR_GATEWAY_WITH_DDS)
else()
  cdpr_executable(cdpr-gateway SOURCES app/main.cpp DEPS cdpr::gateway)
endif()

if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
