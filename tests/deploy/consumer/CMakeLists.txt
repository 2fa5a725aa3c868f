# A user's own tool on the installed core libraries (tests/deploy/install_test.sh package):
#   cmake -S tests/deploy/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<cdpr prefix>
cmake_minimum_required(VERSION 3.25)
project(cdpr_consumer LANGUAGES CXX)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(cdpr 0.1 REQUIRED)

add_executable(cable_lengths cable_lengths.cpp)
target_link_libraries(cable_lengths PRIVATE cdpr::core)
