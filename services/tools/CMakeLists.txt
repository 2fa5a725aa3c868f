# cdpr: the offline command-line tool. Every cmd_*.cpp registers one subcommand.
file(GLOB command_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
cdpr_executable(cdpr SOURCES main.cpp command_registry.cpp cli_support.cpp manual_calibration_live.cpp live_cell.cpp ${command_sources}
  DEPS cdpr::core cdpr::runtime_config CLI11::CLI11 nlohmann_json::nlohmann_json PNG::PNG)
target_compile_definitions(cdpr PRIVATE CDPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}" CDPR_TOOL_VERSION="${PROJECT_VERSION}")
target_include_directories(cdpr PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
if(TARGET cdpr::runtime_service)
  target_link_libraries(cdpr PRIVATE cdpr::runtime_service cdpr::runtime_calibration)
endif()
if(CDPR_CELL_DOCS_DESCRIPTOR)
  target_compile_definitions(cdpr PRIVATE CDPR_CELL_DOCS_DESCRIPTOR="${CDPR_CELL_DOCS_DESCRIPTOR}")
  add_dependencies(cdpr cdpr_cell_docs_descriptor)
endif()
# `cdpr report`: reads MCAP recordings of cdpr-recorder (services/recorder/mcap) and draws its time
# plots with uPlot (the HMI's npm dependency, installed by deploy/build), inlined into the HTML.
set(uplot_dist ${PROJECT_SOURCE_DIR}/hmi/node_modules/uplot/dist)
if(NOT EXISTS ${uplot_dist}/uPlot.iife.min.js)
  message(FATAL_ERROR "services/tools: uPlot is not installed (${uplot_dist}); run deploy/build "
                      "(or: npm ci --prefix ${PROJECT_SOURCE_DIR}/hmi)")
endif()
set(uplot_header ${CMAKE_CURRENT_BINARY_DIR}/generated/uplot_assets.hpp)
add_custom_command(OUTPUT ${uplot_header}
  COMMAND ${CMAKE_COMMAND} -DJS=${uplot_dist}/uPlot.iife.min.js -DCSS=${uplot_dist}/uPlot.min.css
          -DOUT=${uplot_header} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_uplot.cmake
  DEPENDS ${uplot_dist}/uPlot.iife.min.js ${uplot_dist}/uPlot.min.css ${CMAKE_CURRENT_SOURCE_DIR}/embed_uplot.cmake
  COMMENT "Embedding uPlot for cdpr report" VERBATIM)
target_sources(cdpr PRIVATE ${uplot_header})
target_include_directories(cdpr PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
if(TARGET cdpr::mcap)
  target_link_libraries(cdpr PRIVATE cdpr::mcap)
  target_compile_definitions(cdpr PRIVATE CDPR_HAVE_MCAP=1)
endif()
