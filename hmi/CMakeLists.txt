# The operator HMI (TypeScript, Vite, three.js), built into <build>/hmi/dist for cdpr-gateway
# (--hmi-dir). Needs node_modules: deploy/build runs `npm ci` here first.
find_program(CDPR_NPM_EXECUTABLE npm)
if(NOT CDPR_NPM_EXECUTABLE OR NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules)
  message(STATUS "hmi: npm or hmi/node_modules missing (run `npm ci` in hmi/); the HMI is not built")
  return()
endif()

file(GLOB_RECURSE hmi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*
     ${CMAKE_CURRENT_SOURCE_DIR}/index.html ${CMAKE_CURRENT_SOURCE_DIR}/vite.config.ts
     ${CMAKE_CURRENT_SOURCE_DIR}/package.json)
set(CDPR_HMI_DIST ${CMAKE_CURRENT_BINARY_DIR}/dist CACHE INTERNAL "Built HMI files")
add_custom_command(
  OUTPUT ${CDPR_HMI_DIST}/index.html
  COMMAND ${CDPR_NPM_EXECUTABLE} run --silent build -- --outDir ${CDPR_HMI_DIST} --emptyOutDir
          --logLevel warn
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS ${hmi_sources}
  COMMENT "Building the HMI (vite)")
add_custom_target(hmi ALL DEPENDS ${CDPR_HMI_DIST}/index.html)

if(BUILD_TESTING)
  add_test(NAME hmi_unit COMMAND ${CDPR_NPM_EXECUTABLE} test --silent
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(hmi_unit PROPERTIES LABELS hmi TIMEOUT 300)
endif()
