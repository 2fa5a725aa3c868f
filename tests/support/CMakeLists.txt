# Shared helpers of the tests: the reference cells and deterministic random poses.
add_library(cdpr_test_support STATIC test_cells.cpp)
target_include_directories(cdpr_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(cdpr_test_support PUBLIC cdpr::core_model cdpr::runtime_config)
target_compile_definitions(cdpr_test_support PUBLIC CDPR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
cdpr_target_warnings(cdpr_test_support)
