# tests/soak (soak_test.sh), label "soak":
#  - the default pacing of deploy/run (paced), in CI: the ROMP test trajectory repeating with plate
#    M1 and ROWC's cleaning raster, CDPR_PACED_SOAK_SECONDS (180 s) of drive time each with the
#    recorder on: completed, no safety stop, no slack, ROWC within its tension bounds, memory flat,
#    recordings inside their disk budget;
#  - strict realtime (the cell PC): the ROWC raster for 10 minutes, also no slipped drive cycles and
#    compute overruns below 0.1 % (disabled here, see below). CDPR_SOAK_SECONDS shortens it.
if(NOT TARGET cdpr-launch OR NOT TARGET cdpr-recorder)
  return()
endif()
set(CDPR_SOAK_SECONDS 600 CACHE STRING "[s] drive time of the realtime soak test")
set(CDPR_PACED_SOAK_SECONDS 180 CACHE STRING "[s] drive time of each paced soak test")
# The machine's own wake-up latency is measured beside the cell when the benchmarks are built
# (tests/latency/timer_jitter).
set(soak_jitter "")
if(CDPR_BUILD_BENCHMARKS)
  set(soak_jitter ${PROJECT_BINARY_DIR}/tests/latency/timer_jitter)
endif()
add_test(NAME soak.rowc_cleaning_realtime
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.sh $<TARGET_FILE:cdpr-launch> ${CMAKE_CURRENT_BINARY_DIR}
                 ${CDPR_SOAK_SECONDS} ${soak_jitter})
# Realtime: alone on the machine (nothing else may take its cores).
# Disabled: the 2-core test VM stalls threads for longer than the 10 ms DriveCommand deadline
# several times a minute (timer_jitter beside the soak: a SCHED_FIFO thread woke up to 29.6 ms
# late, 15 times over 10 ms in 12 s), so a realtime cell there ends in a safety stop within the
# first minute, whatever the services do (docs/open-points.md). The ROWC raster itself runs to
# completion (lockstep, and ControlCycleClosedLoop.RowcCleaningRaster...). Run it on the cell PC with
# `bash tests/soak/soak_test.sh build/services/launcher/cdpr-launch /tmp/soak 600 [timer_jitter]`.
set_tests_properties(soak.rowc_cleaning_realtime PROPERTIES LABELS soak TIMEOUT 1200 RUN_SERIAL TRUE DISABLED TRUE)

# Paced (deploy/run's default): an ordinary, loaded machine must keep the cell up, so the paced
# soaks run beside the other tests, whole lockstep cells included (a paced cell takes about half a
# core; its wall-clock minutes would otherwise hold the cell_stack lock and idle a core). One paced
# soak at a time (paced_soak), each started first (COST), so that their minutes overlap the rest.
add_test(NAME soak.romp_test_trajectory_m1_paced
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.sh $<TARGET_FILE:cdpr-launch> ${CMAKE_CURRENT_BINARY_DIR}
                 ${CDPR_PACED_SOAK_SECONDS} ${soak_jitter})
set_tests_properties(soak.romp_test_trajectory_m1_paced PROPERTIES LABELS "soak;paced" TIMEOUT 1000
                     RESOURCE_LOCK paced_soak COST 1000
                     ENVIRONMENT "CDPR_SOAK_CELL=romp;CDPR_SOAK_PROGRAM=romp-test-trajectory;CDPR_SOAK_LOAD=M1;CDPR_SOAK_PACING=paced;CDPR_SOAK_RT_PRIORITY=0")
add_test(NAME soak.rowc_cleaning_paced
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.sh $<TARGET_FILE:cdpr-launch> ${CMAKE_CURRENT_BINARY_DIR}
                 ${CDPR_PACED_SOAK_SECONDS} ${soak_jitter})
set_tests_properties(soak.rowc_cleaning_paced PROPERTIES LABELS "soak;paced" TIMEOUT 1000
                     RESOURCE_LOCK paced_soak COST 1000
                     ENVIRONMENT "CDPR_SOAK_CELL=rowc;CDPR_SOAK_PROGRAM=rowc-cleaning;CDPR_SOAK_PACING=paced;CDPR_SOAK_TENSION_BOUNDS=1;CDPR_SOAK_RT_PRIORITY=0")
