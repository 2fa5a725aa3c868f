# services/runtime: process plumbing (configuration, DDS, logging, lifecycle). Never included by core.
set(runtime_include ${CMAKE_CURRENT_SOURCE_DIR}/include)

cdpr_library(runtime_config SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/config
             INCLUDE_DIR ${runtime_include} DEPS cdpr::core_model cdpr::proto)
if(TARGET cdpr_dds_types)
  cdpr_library(runtime_dds SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/dds
               INCLUDE_DIR ${runtime_include}
               DEPS cdpr::dds_types CycloneDDS::ddsc spdlog::spdlog Threads::Threads)
  # The checked-in Cyclone configurations (fallback for build trees) and the version reported on
  # ServiceStatus.
  target_compile_definitions(cdpr_runtime_dds PUBLIC
    CDPR_CYCLONEDDS_SOURCE_DIR="${PROJECT_SOURCE_DIR}/deploy/cyclonedds"
    CDPR_VERSION="${PROJECT_VERSION}")
  # libsystemd: sd_notify READY / WATCHDOG under systemd units (docs/install.md); a no-op elsewhere.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
  cdpr_library(runtime_service SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/service
               INCLUDE_DIR ${runtime_include}
               DEPS cdpr::runtime_dds cdpr::runtime_config spdlog::spdlog CLI11::CLI11
               PRIVATE_DEPS PkgConfig::SYSTEMD)
  # Client side of the guided manual calibration (cdpr tool, gateway).
  cdpr_library(runtime_calibration SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/calibration
               INCLUDE_DIR ${runtime_include}
               DEPS cdpr::runtime_dds cdpr::core_calibration cdpr::core_control cdpr::core_model)
  # Process supervisor: starts services, waits for their ServiceStatus, leaves none behind.
  cdpr_library(runtime_launch SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src/launch
               INCLUDE_DIR ${runtime_include}
               DEPS cdpr::runtime_service Threads::Threads)
endif()
