# services/core: the mathematics of the product. Eigen only: no DDS, no I/O, no logging.
# One static library per area, in dependency order; cdpr::core links them all.
set(core_include ${CMAKE_CURRENT_SOURCE_DIR}/include)

function(cdpr_core_module area)
  cdpr_library(core_${area} SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/${area}
               INCLUDE_DIR ${core_include} DEPS ${ARGN})
endfunction()

cdpr_core_module(model Eigen3::Eigen)
# Every translation unit that uses the core checks Eigen::internal::set_is_malloc_allowed(false):
# the allocation-free tests of the per-cycle functions rely on it.
target_compile_definitions(cdpr_core_model PUBLIC EIGEN_RUNTIME_NO_MALLOC)
cdpr_core_module(tda cdpr::core_model)
cdpr_core_module(estimation cdpr::core_model)
cdpr_core_module(control cdpr::core_tda cdpr::core_estimation)
cdpr_core_module(trajectory cdpr::core_tda)
cdpr_core_module(safety cdpr::core_model)
cdpr_core_module(calibration cdpr::core_estimation)
cdpr_core_module(plant cdpr::core_model)

add_library(cdpr_core INTERFACE)
target_link_libraries(cdpr_core INTERFACE cdpr::core_model cdpr::core_tda cdpr::core_estimation
  cdpr::core_control cdpr::core_trajectory cdpr::core_safety cdpr::core_calibration cdpr::core_plant)
add_library(cdpr::core ALIAS cdpr_core)
