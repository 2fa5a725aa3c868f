# drive_latency: the end-to-end latency benchmark of the control loop over DDS (deploy/bench-latency).
if(NOT TARGET cdpr::runtime_launch OR NOT TARGET cdpr::runtime_config)
  return()
endif()
cdpr_executable(drive_latency SOURCES drive_latency.cpp
                DEPS cdpr::runtime_launch cdpr::runtime_service cdpr::runtime_config CLI11::CLI11
                     nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(drive_latency PRIVATE CDPR_LATENCY_BINARY_DIR="${PROJECT_BINARY_DIR}")

# timer_jitter: how late a periodic thread wakes on each CPU of this machine (cyclictest-like).
cdpr_executable(timer_jitter SOURCES timer_jitter.cpp DEPS CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
