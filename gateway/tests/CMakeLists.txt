# Gateway tests (ctest label "gateway"):
#   gateway_unit_tests    pure pieces: tokens, rate limiter, lease, protocol codec, handshake policy,
#                         static file resolution, command routing, golden messages
#   gateway_server_tests  the real GatewayServer on an ephemeral loopback port, Beast clients
#                         (tls_test.cpp: HTTPS/WSS with make-certs.sh's certificates, close_notify)
#   gateway_node_client   @foxglove/ws-protocol FoxgloveClient against cdpr-gateway-test-server,
#                         over WS and over WSS with the test CA of deploy/security/make-certs.sh
#                         (needs `npm ci --prefix gateway/tests/node` once; skipped without it)
#   gateway_netns_tls     a non-loopback bind in a network namespace (netns_tls_test.sh)
#   gateway_browser_tls   Chromium: https://...?token=, session cookie, reload, foreign origin
#                         (browser_tls_test.mjs; needs the HMI build and hmi/node_modules)
include(GoogleTest)

# Test fixtures: example messages, the synthetic cell source, the Beast test client.
add_library(cdpr_gateway_test_support STATIC
  support/example_cell_messages.cpp support/synthetic_cell_source.cpp support/foxglove_test_client.cpp)
target_include_directories(cdpr_gateway_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(cdpr_gateway_test_support PUBLIC cdpr::gateway Boost::headers nlohmann_json::nlohmann_json)
cdpr_target_warnings(cdpr_gateway_test_support)

# The cdpr-gateway command line with the synthetic source (for the Node client test).
cdpr_executable(cdpr-gateway-test-server SOURCES support/test_server_main.cpp DEPS cdpr_gateway_test_support)

# Writes the golden messages of tests/data/hmi: cdpr-gateway-golden-generator <output dir>.
cdpr_executable(cdpr-gateway-golden-generator SOURCES golden/generate_golden_messages.cpp golden/golden_catalog.cpp
                DEPS cdpr_gateway_test_support)
target_include_directories(cdpr-gateway-golden-generator PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/golden)

set(golden_dir ${PROJECT_SOURCE_DIR}/tests/data/hmi)

file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*_test.cpp)
add_executable(gateway_unit_tests ${unit_sources} golden/golden_catalog.cpp)
target_include_directories(gateway_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/golden)
target_link_libraries(gateway_unit_tests PRIVATE cdpr_gateway_test_support GTest::gtest_main)
target_compile_definitions(gateway_unit_tests PRIVATE CDPR_GOLDEN_DIR="${golden_dir}")
cdpr_target_warnings(gateway_unit_tests)
gtest_discover_tests(gateway_unit_tests TEST_PREFIX "gateway_unit." PROPERTIES LABELS gateway TIMEOUT 60 DISCOVERY_TIMEOUT 60)

file(GLOB server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*_test.cpp)
add_executable(gateway_server_tests ${server_sources})
target_link_libraries(gateway_server_tests PRIVATE cdpr_gateway_test_support GTest::gtest_main
                      OpenSSL::SSL OpenSSL::Crypto)
# tls_test.cpp makes its certificates with the product's script.
target_compile_definitions(gateway_server_tests PRIVATE
                           CDPR_MAKE_CERTS="${PROJECT_SOURCE_DIR}/deploy/security/make-certs.sh")
cdpr_target_warnings(gateway_server_tests)
gtest_discover_tests(gateway_server_tests TEST_PREFIX "gateway_server." PROPERTIES LABELS gateway TIMEOUT 60 DISCOVERY_TIMEOUT 60)

# Node: the Foxglove reference client subscribing to every channel and decoding it with protobufjs.
find_program(CDPR_NODE_EXECUTABLE node)
if(CDPR_NODE_EXECUTABLE)
  add_test(NAME gateway_node_client
           COMMAND ${CDPR_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/node/run_tests.mjs)
  set_tests_properties(gateway_node_client PROPERTIES
    LABELS gateway TIMEOUT 90 SKIP_RETURN_CODE 77
    ENVIRONMENT "CDPR_GATEWAY_TEST_SERVER=$<TARGET_FILE:cdpr-gateway-test-server>;CDPR_GOLDEN_DIR=${golden_dir}")
endif()

# Chromium over HTTPS/WSS (browser_tls_test.mjs) and a non-loopback bind in a network namespace.
find_program(CDPR_GATEWAY_OPENSSL openssl)
if(CDPR_GATEWAY_OPENSSL AND CDPR_NODE_EXECUTABLE)
  add_test(NAME gateway_browser_tls
           COMMAND ${CDPR_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/browser_tls_test.mjs
                   $<TARGET_FILE:cdpr-gateway-test-server> ${PROJECT_SOURCE_DIR}/deploy/security/make-certs.sh
                   ${PROJECT_BINARY_DIR}/hmi/dist)
  set_tests_properties(gateway_browser_tls PROPERTIES LABELS "gateway;browser" TIMEOUT 120 SKIP_RETURN_CODE 77)
endif()
if(CDPR_GATEWAY_OPENSSL)
  add_test(NAME gateway_netns_tls
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_tls_test.sh $<TARGET_FILE:cdpr-gateway-test-server>
                   ${PROJECT_SOURCE_DIR}/deploy/security/make-certs.sh)
  set_tests_properties(gateway_netns_tls PROPERTIES LABELS "gateway;netns" TIMEOUT 60 SKIP_RETURN_CODE 77)
endif()

# The DDS bridge (gateway/dds):
#   gateway_dds_unit_tests         snapshot assembly, geometry and path messages (no processes)
#   gateway_dds_integration_tests  cdpr-sim + cdpr-control + cdpr-gateway --cell as processes, a
#                                  WebSocket client and a DDS probe (needs the integration harness);
#                                  cdpr-recorder recording the gateway's audit trail
if(TARGET cdpr::gateway_dds)
  file(GLOB dds_unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dds/*_unit_test.cpp)
  if(dds_unit_sources)
    add_executable(gateway_dds_unit_tests ${dds_unit_sources})
    target_link_libraries(gateway_dds_unit_tests PRIVATE cdpr::gateway_dds cdpr_test_support GTest::gtest_main)
    cdpr_target_warnings(gateway_dds_unit_tests)
    gtest_discover_tests(gateway_dds_unit_tests TEST_PREFIX "gateway_dds_unit." PROPERTIES LABELS gateway TIMEOUT 60
                         DISCOVERY_TIMEOUT 60)
  endif()
  # cdpr_integration_support is defined later (tests/integration/support) under these conditions.
  file(GLOB dds_integration_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dds/*_integration_test.cpp)
  if(dds_integration_sources AND TARGET cdpr::runtime_launch AND TARGET cdpr::sim_service AND TARGET cdpr-control)
    add_executable(gateway_dds_integration_tests ${dds_integration_sources})
    target_link_libraries(gateway_dds_integration_tests PRIVATE cdpr_integration_support cdpr_gateway_test_support
                          cdpr_test_support cdpr::mcap GTest::gtest_main)
    target_compile_definitions(gateway_dds_integration_tests PRIVATE
                               CDPR_GATEWAY_EXECUTABLE="$<TARGET_FILE:cdpr-gateway>")
    add_dependencies(gateway_dds_integration_tests cdpr-gateway cdpr-sim cdpr-control cdpr-recorder)
    cdpr_target_warnings(gateway_dds_integration_tests)
    gtest_discover_tests(gateway_dds_integration_tests TEST_PREFIX "gateway_dds." PROPERTIES LABELS "gateway;integration"
                         TIMEOUT 180 RESOURCE_LOCK cell_stack DISCOVERY_TIMEOUT 60)
  endif()
endif()
