# tests/docs: the documentation the sources cite is in the repository (label "docs").
#  docs.citations            every docs/... page a comment cites exists, design pages are cited as
#                            docs/design/<page>.md and a quoted section is a heading of that page
#  docs.citations_self_test  the checker finds each kind of violation in a small fixture tree
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME docs.citations
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_citations.py
                   --root ${PROJECT_SOURCE_DIR})
  add_test(NAME docs.citations_self_test
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_citations.py --self-test)
else()
  # Not a skip: without python3 the check cannot run, and that must show.
  add_test(NAME docs.citations COMMAND sh -c "echo 'python3 not found: docs.citations cannot run'; exit 1")
endif()
set_tests_properties(docs.citations PROPERTIES LABELS docs TIMEOUT 60)
if(TEST docs.citations_self_test)
  set_tests_properties(docs.citations_self_test PROPERTIES LABELS docs TIMEOUT 60)
endif()
