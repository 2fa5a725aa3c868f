# services/foxglove: the cell as Foxglove's well-known messages (foxglove.FrameTransforms,
# foxglove.SceneUpdate, foxglove.PoseInFrame, foxglove.Log), built from plain cell data so that the
# gateway (live) and the recorder (MCAP files) publish the same scene. Protobuf only, no DDS.
cdpr_library(foxglove_scene SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/src
             INCLUDE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/include
             DEPS cdpr::foxglove_proto)
