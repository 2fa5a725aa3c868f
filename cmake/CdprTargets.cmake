# Helpers shared by every CMakeLists of the project.
include(GNUInstallDirs)  # CMAKE_INSTALL_INCLUDEDIR of the exported include directories

# Project warning flags; errors when CDPR_WERROR is on.
function(cdpr_target_warnings target)
  target_compile_options(${target} PRIVATE
    $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wnon-virtual-dtor -Woverloaded-virtual>
    $<$<COMPILE_LANGUAGE:C>:-Wall -Wextra>
    $<$<BOOL:${CDPR_WERROR}>:-Werror>)
endfunction()

# add_subdirectory for folders whose CMakeLists may not exist yet in a partial checkout.
function(cdpr_add_subdirectory_if_present dir)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endfunction()

# A library of the project: sources are every .cpp under SOURCE_DIR; public headers live under
# INCLUDE_DIR. Creates target cdpr_<name> with alias cdpr::<name>. A module without sources is an
# INTERFACE library.
function(cdpr_library name)
  cmake_parse_arguments(ARG "" "SOURCE_DIR;INCLUDE_DIR" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${ARG_SOURCE_DIR}/*.cpp)
  if(sources)
    add_library(cdpr_${name} STATIC ${sources})
    target_include_directories(cdpr_${name} PUBLIC $<BUILD_INTERFACE:${ARG_INCLUDE_DIR}>
                                                   $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(cdpr_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    target_compile_features(cdpr_${name} PUBLIC cxx_std_20)
    set_target_properties(cdpr_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    cdpr_target_warnings(cdpr_${name})
  else()
    add_library(cdpr_${name} INTERFACE)
    target_include_directories(cdpr_${name} INTERFACE $<BUILD_INTERFACE:${ARG_INCLUDE_DIR}>
                                                      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
    target_link_libraries(cdpr_${name} INTERFACE ${ARG_DEPS})
    target_compile_features(cdpr_${name} INTERFACE cxx_std_20)
  endif()
  add_library(cdpr::${name} ALIAS cdpr_${name})
endfunction()

# An executable of the project with the project warnings.
function(cdpr_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  cdpr_target_warnings(${name})
endfunction()
