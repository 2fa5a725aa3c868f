# tests/deploy: deploy/compose.yaml against the launcher's plan (label "deploy").
#  deploy.compose_plan: compose_test.py (docker-compose config when installed, else PyYAML); skips
#  (77) when cdpr-launch is not part of the build or neither YAML reader is available.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(NOT Python3_Interpreter_FOUND)
  add_test(NAME deploy.compose_plan COMMAND bash -c "echo 'SKIP: python3 not found'; exit 77")
elseif(TARGET cdpr-launch)
  add_test(NAME deploy.compose_plan
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.py
                   --launcher $<TARGET_FILE:cdpr-launch> --source ${PROJECT_SOURCE_DIR})
  # The same with the PyYAML reader (what runs where docker-compose is not installed).
  add_test(NAME deploy.compose_plan_pyyaml
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compose_test.py
                   --launcher $<TARGET_FILE:cdpr-launch> --source ${PROJECT_SOURCE_DIR} --renderer pyyaml)
  set_tests_properties(deploy.compose_plan_pyyaml PROPERTIES LABELS "deploy;compose" TIMEOUT 300 SKIP_RETURN_CODE 77)
else()
  add_test(NAME deploy.compose_plan COMMAND bash -c "echo 'SKIP: cdpr-launch is not part of this build'; exit 77")
endif()
set_tests_properties(deploy.compose_plan PROPERTIES LABELS "deploy;compose" TIMEOUT 300 SKIP_RETURN_CODE 77)

# Installation, package, units (label "deploy"; docs/install.md, "How it is tested").
#  deploy.install           cmake --install into <build>/deploy-prefix, the FHS layout (fixture)
#  deploy.installed_lockstep a lockstep program run from the prefix, no build tree on PATH
#  deploy.cmake_package     find_package(cdpr) -> cdpr::core in a user's project (tests/deploy/consumer)
#  deploy.systemd_units     the installed units equal the launcher's plan; systemd-analyze verify
#  deploy.deb               cpack -G DEB of this tree, dpkg-deb -I/-c, dpkg --root, run, purge
#  deploy.compose_netns     deploy/compose.yaml run without Docker: one network namespace per service
# The unit generator itself (escaping, restart policies, realtime settings, start order).
if(TARGET cdpr::launcher)
  include(GoogleTest)
  cdpr_executable(deploy_unit_tests SOURCES systemd_units_unit_test.cpp DEPS cdpr::launcher GTest::gtest_main)
  gtest_discover_tests(deploy_unit_tests TEST_PREFIX "deploy_unit." PROPERTIES LABELS deploy TIMEOUT 60
                       DISCOVERY_TIMEOUT 60)
endif()
if(TARGET cdpr-launch AND Python3_Interpreter_FOUND)
  set(deploy_prefix ${PROJECT_BINARY_DIR}/deploy-prefix)
  add_test(NAME deploy.install
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh install ${PROJECT_BINARY_DIR} ${deploy_prefix})
  set_tests_properties(deploy.install PROPERTIES LABELS deploy TIMEOUT 120 FIXTURES_SETUP cdpr_prefix
                      )
  add_test(NAME deploy.installed_lockstep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh lockstep ${deploy_prefix})
  add_test(NAME deploy.cmake_package
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh package ${deploy_prefix} ${PROJECT_SOURCE_DIR})
  add_test(NAME deploy.systemd_units
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/systemd_units_test.py --prefix ${deploy_prefix})
  set_tests_properties(deploy.installed_lockstep deploy.cmake_package deploy.systemd_units PROPERTIES
                       LABELS deploy TIMEOUT 180 FIXTURES_REQUIRED cdpr_prefix
                       SKIP_RETURN_CODE 77)
  set_tests_properties(deploy.installed_lockstep PROPERTIES RESOURCE_LOCK cell_stack)
  add_test(NAME deploy.deb
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deb_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${PROJECT_VERSION})
  set_tests_properties(deploy.deb PROPERTIES LABELS deploy TIMEOUT 300 RESOURCE_LOCK cell_stack)
  add_test(NAME deploy.compose_netns
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compose_netns_test.py
                   --build ${PROJECT_BINARY_DIR} --source ${PROJECT_SOURCE_DIR} --prefix ${deploy_prefix})
  set_tests_properties(deploy.compose_netns PROPERTIES LABELS "deploy;compose;netns" TIMEOUT 300 SKIP_RETURN_CODE 77
                       FIXTURES_REQUIRED cdpr_prefix RESOURCE_LOCK cell_stack)
endif()
