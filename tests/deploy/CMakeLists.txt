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
