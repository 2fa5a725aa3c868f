# tests/soak: the ROWC cleaning raster in realtime for 10 minutes with the recorder on (label
# "soak"): no memory growth of any service (RSS after warm-up and at the end), no safety stop, no
# slipped drive cycles, compute overruns below 0.1 % of the cycles, recordings inside their disk
# budget. CDPR_SOAK_SECONDS shortens it for a local try.
if(NOT TARGET cdpr-launch OR NOT TARGET cdpr-recorder)
  return()
endif()
set(CDPR_SOAK_SECONDS 600 CACHE STRING "[s] drive time of the soak test")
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
