# tests/runtime: the DDS / service runtime layer against real Cyclone DDS on loopback, with the
# checked-in deploy/cyclonedds/local.xml. Every test runs in its own process (gtest_discover_tests),
# picks its own domain id and a unique partition, and bounds every wait, so `ctest -j` is safe.
if(NOT TARGET cdpr::runtime_service)
  return()
endif()

set(cdpr_runtime_test_xml ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/local.xml)

# A real separate process for the liveliness and signal tests.
cdpr_executable(runtime_test_peer SOURCES peer_process.cpp DEPS cdpr::runtime_service CLI11::CLI11)

file(GLOB runtime_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
cdpr_executable(runtime_tests SOURCES ${runtime_test_sources}
                DEPS cdpr::runtime_service GTest::gtest_main)
target_include_directories(runtime_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(runtime_tests PRIVATE
  CDPR_TEST_CYCLONEDDS_XML="${cdpr_runtime_test_xml}"
  CDPR_TEST_PEER="$<TARGET_FILE:runtime_test_peer>")
add_dependencies(runtime_tests runtime_test_peer)
gtest_discover_tests(runtime_tests PROPERTIES LABELS runtime TIMEOUT 60 DISCOVERY_TIMEOUT 60)
