# Installation (cmake --install), the CMake package of the core libraries and the Debian package
# (cpack -G DEB). Included last by the root CMakeLists, when every target exists. docs/install.md.
#
#   <prefix>/bin/                    cdpr, cdpr-launch, cdpr-sim, cdpr-safety, cdpr-estimation,
#                                    cdpr-control, cdpr-trajectory, cdpr-recorder, cdpr-gateway
#   <prefix>/share/cdpr/cells/       reference cell files     .../cyclonedds/  Cyclone DDS XMLs
#   <prefix>/share/cdpr/programs/    G-code programs          .../security/    DDS Security templates
#   <prefix>/share/cdpr/hmi/         the built HMI            .../debian/      maintainer scripts
#   <prefix>/lib/systemd/system/     one unit per service of the launcher's plan, cdpr.target
#   <prefix>/include/cdpr/, <prefix>/lib/libcdpr_core_*.a, <prefix>/lib/cmake/cdpr/
#                                    find_package(cdpr) -> cdpr::core (and cdpr::core_<area>)
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(cdpr_share_dir ${CMAKE_INSTALL_DATADIR}/cdpr)

# Executables.
foreach(program cdpr cdpr-launch cdpr-sim cdpr-safety cdpr-estimation cdpr-control cdpr-trajectory cdpr-recorder
                cdpr-gateway)
  if(TARGET ${program})
    install(TARGETS ${program} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()

# Data: cells, Cyclone XMLs, G-code programs, the DDS Security templates, the HMI, the docs.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/cells ${PROJECT_SOURCE_DIR}/deploy/cyclonedds
                  ${PROJECT_SOURCE_DIR}/deploy/programs
        DESTINATION ${cdpr_share_dir})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/security/README.md ${PROJECT_SOURCE_DIR}/deploy/security/governance.xml
              ${PROJECT_SOURCE_DIR}/deploy/security/writers.txt
              ${PROJECT_SOURCE_DIR}/deploy/security/permissions.xml.in
              ${PROJECT_SOURCE_DIR}/deploy/security/cyclonedds-security.xml.in
        DESTINATION ${cdpr_share_dir}/security)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/security/make-certs.sh DESTINATION ${cdpr_share_dir}/security)
if(TARGET hmi)
  install(DIRECTORY ${CDPR_HMI_DIST}/ DESTINATION ${cdpr_share_dir}/hmi)
endif()
install(FILES ${PROJECT_SOURCE_DIR}/docs/install.md ${PROJECT_SOURCE_DIR}/docs/operations.md
              ${PROJECT_SOURCE_DIR}/docs/cell-file.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The maintainer scripts (also in the .deb's control archive): a plain install sets up a cell PC
# with `sudo <prefix>/share/cdpr/debian/postinst configure`.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/debian/postinst ${PROJECT_SOURCE_DIR}/deploy/debian/prerm
                 ${PROJECT_SOURCE_DIR}/deploy/debian/postrm
        DESTINATION ${cdpr_share_dir}/debian)

# systemd units, generated from the launcher's plan by the installed cdpr-launch (so that the
# units name the executables of this prefix): realtime pacing, SCHED_FIFO 80 for the drives
# (control 79, safety 78, trajectory and estimation 77), the recorder, safety latched
# (--require-reset), the gateway on every interface (tokens from /etc/cdpr/gateway.tokens).
set(CDPR_SYSTEMD_RT_PRIORITY 80 CACHE STRING "SCHED_FIFO priority of cdpr-sim in the systemd units")
if(TARGET cdpr-launch)
  install(CODE "
    get_filename_component(cdpr_prefix \"\${CMAKE_INSTALL_PREFIX}\" ABSOLUTE BASE_DIR \"\$ENV{PWD}\")
    set(cdpr_root \"\$ENV{DESTDIR}\${cdpr_prefix}\")
    file(REMOVE_RECURSE \"\${cdpr_root}/lib/systemd/system\")
    execute_process(
      COMMAND \"\${cdpr_root}/${CMAKE_INSTALL_BINDIR}/cdpr-launch\" romp --print-plan --systemd
              \"\${cdpr_root}/lib/systemd/system\" --prefix \"\${cdpr_prefix}\" --realtime --domain 0
              --rt-priority ${CDPR_SYSTEMD_RT_PRIORITY} --record --require-reset --bind 0.0.0.0 --log-level info
      RESULT_VARIABLE cdpr_result OUTPUT_VARIABLE cdpr_units ERROR_VARIABLE cdpr_error)
    if(NOT cdpr_result EQUAL 0)
      message(FATAL_ERROR \"systemd units: cdpr-launch --print-plan --systemd failed (\${cdpr_result}): \${cdpr_error}\")
    endif()
    string(REPLACE \"\\n\" \";\" cdpr_units \"\${cdpr_units}\")
    foreach(unit \${cdpr_units})
      if(unit)
        message(STATUS \"Generating: \${unit}\")
        list(APPEND CMAKE_INSTALL_MANIFEST_FILES \"\${unit}\")
      endif()
    endforeach()")
endif()

# The CMake package of the core libraries (Eigen only): find_package(cdpr) gives cdpr::core.
set(cdpr_core_targets cdpr_core_model cdpr_core_tda cdpr_core_estimation cdpr_core_control cdpr_core_trajectory
                      cdpr_core_safety cdpr_core_calibration cdpr_core_plant cdpr_core)
foreach(target ${cdpr_core_targets})
  string(REGEX REPLACE "^cdpr_" "" export_name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
endforeach()
install(TARGETS ${cdpr_core_targets} EXPORT cdprTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/services/core/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(cdpr_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/cdpr)
install(EXPORT cdprTargets NAMESPACE cdpr:: DESTINATION ${cdpr_cmake_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cdprConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/cdprConfig.cmake INSTALL_DESTINATION ${cdpr_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cdprConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cdprConfig.cmake ${PROJECT_BINARY_DIR}/cdprConfigVersion.cmake
        DESTINATION ${cdpr_cmake_dir})

# Debian package: cpack -G DEB in the build tree -> cdpr_<version>_amd64.deb (docs/install.md).
set(CPACK_PACKAGE_NAME cdpr)
set(CPACK_PACKAGE_VENDOR "cdpr")
set(CPACK_PACKAGE_CONTACT "CDPR maintainers <cdpr@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION
    "Services of a cable-driven parallel robot cell over Cyclone DDS (drives/simulation, safety, estimation,\n"
    "control, trajectory, recorder), the HMI gateway, the cdpr tool, systemd units of a cell PC\n"
    "and the CMake package of the core libraries.")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_SET_DESTDIR ON)  # install with DESTDIR: the units name /usr/bin, not the staging dir
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, passwd, openssl")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/deploy/debian/postinst
                                       ${PROJECT_SOURCE_DIR}/deploy/debian/prerm
                                       ${PROJECT_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
