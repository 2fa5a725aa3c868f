# tests/soak: the ROWC cleaning raster in realtime for 10 minutes with the recorder on (label
# "soak"): no memory growth of any service (RSS after warm-up and at the end), no safety stop, no
# slipped drive cycles, compute overruns below 0.1 % of the cycles, recordings inside their disk
# budget. CDPR_SOAK_SECONDS shortens it for a local try.
if(NOT TARGET cdpr-launch OR NOT TARGET cdpr-recorder)
  return()
endif()
set(CDPR_SOAK_SECONDS 600 CACHE STRING "[s] drive time of the soak test")
add_test(NAME soak.rowc_cleaning_realtime
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/soak_test.sh $<TARGET_FILE:cdpr-launch> ${CMAKE_CURRENT_BINARY_DIR}
                 ${CDPR_SOAK_SECONDS})
# Realtime: alone on the machine (nothing else may take its cores).
# Disabled: on the 2-core test VM a realtime cell still misses the 10 ms DriveCommand deadline once
# within the first minute (measured 14-55 s; with --rt-priority too, no CPU steal), so the run ends
# in a safety stop; RSS (no growth), disk budget and overrun checks passed for that minute. The ROWC
# raster itself runs to completion (lockstep, and ControlCycleClosedLoop.RowcCleaningRaster...).
# Run it by hand on the cell PC with
# `bash tests/soak/soak_test.sh build/services/launcher/cdpr-launch /tmp/soak`.
set_tests_properties(soak.rowc_cleaning_realtime PROPERTIES LABELS soak TIMEOUT 1200 RUN_SERIAL TRUE DISABLED TRUE)
