# Fuzzing of the G-code interpreter (tests/fuzz/gcode_fuzz.cpp), ctest name: fuzz_gcode.
#  - clang: a libFuzzer executable (-fsanitize=fuzzer,address,undefined); the test runs it for
#    CDPR_FUZZ_SECONDS (default 20 s) on the checked-in corpus (new inputs go to a scratch copy).
#    For coverage guidance inside the libraries configure the build with
#    CMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address" as well.
#  - other compilers: the same harness with a replay main(); the test replays the corpus.
set(CDPR_FUZZ_SECONDS 20 CACHE STRING "Duration of the fuzz_gcode test with libFuzzer [s]")
set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/gcode)
add_executable(fuzz_gcode gcode_fuzz.cpp)
# The interpreter's own library only (cdpr::core would build every kernel in the clang tree too).
target_link_libraries(fuzz_gcode PRIVATE cdpr::core_trajectory cdpr_test_support)
cdpr_target_warnings(fuzz_gcode)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_options(fuzz_gcode PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
  target_link_options(fuzz_gcode PRIVATE -fsanitize=fuzzer,address,undefined)
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus_scratch)
  add_test(NAME fuzz_gcode
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0
                   $<TARGET_FILE:fuzz_gcode> -max_total_time=${CDPR_FUZZ_SECONDS} -max_len=4096
                   -timeout=10 -rss_limit_mb=2048 ${scratch} ${corpus})
  set_tests_properties(fuzz_gcode PROPERTIES LABELS fuzz TIMEOUT 300)
  file(MAKE_DIRECTORY ${scratch})
else()
  target_compile_definitions(fuzz_gcode PRIVATE CDPR_FUZZ_REPLAY_MAIN)
  add_test(NAME fuzz_gcode COMMAND fuzz_gcode ${corpus})
  set_tests_properties(fuzz_gcode PROPERTIES LABELS fuzz TIMEOUT 120)
  # A real libFuzzer run as well: a clang-built tree of the harness and the libraries.
  find_program(CDPR_CLANGXX clang++)
  if(CDPR_CLANGXX)
    add_test(NAME fuzz_gcode_libfuzzer
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_libfuzzer.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR} ${CDPR_FUZZ_SECONDS})
        # Its clang build takes both cores: never beside a whole-cell test.
    set_tests_properties(fuzz_gcode_libfuzzer PROPERTIES LABELS fuzz TIMEOUT 2400 RESOURCE_LOCK cell_stack)
  endif()
endif()
