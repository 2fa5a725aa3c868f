# cdpr: the offline command-line tool. Every cmd_*.cpp registers one subcommand.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
cdpr_executable(cdpr SOURCES main.cpp command_registry.cpp cli_support.cpp manual_calibration_live.cpp ${command_sources}
  DEPS cdpr::core cdpr::runtime_config CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(cdpr PRIVATE CDPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CDPR_TOOL_VERSION="${PROJECT_VERSION}")
target_include_directories(cdpr PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(TARGET cdpr::runtime_service)
  target_link_libraries(cdpr PRIVATE cdpr::runtime_service cdpr::runtime_calibration)
endif()
if(CDPR_CELL_DOCS_DESCRIPTOR)
  target_compile_definitions(cdpr PRIVATE CDPR_CELL_DOCS_DESCRIPTOR="${CDPR_CELL_DOCS_DESCRIPTOR}")
  add_dependencies(cdpr cdpr_cell_docs_descriptor)
endif()
# `cdpr report`: reads MCAP recordings of cdpr-recorder (services/recorder/mcap).
if(TARGET cdpr::mcap)
  target_link_libraries(cdpr PRIVATE cdpr::mcap)
  target_compile_definitions(cdpr PRIVATE CDPR_HAVE_MCAP=1)
endif()
