# Foxglove's well-known schemas (foxglove.SceneUpdate, foxglove.FrameTransforms, ...) in C++.
# The .proto files are generated at build time by generate_proto.mjs from the @foxglove/schemas
# npm package (installed here by deploy/build: npm ci in idl/foxglove), then compiled with protoc.
# Only the schemas the cell publishes and what they import are compiled.
find_program(CDPR_NODE_EXECUTABLE node REQUIRED)
set(foxglove_package ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/@foxglove/schemas/package.json)
if(NOT EXISTS ${foxglove_package})
  message(FATAL_ERROR "idl/foxglove: @foxglove/schemas is not installed; run deploy/build "
                      "(or: npm ci --prefix ${CMAKE_CURRENT_SOURCE_DIR})")
endif()

set(foxglove_schemas
  ArrowPrimitive Color CubePrimitive CylinderPrimitive FrameTransform FrameTransforms KeyValuePair
  LinePrimitive Log ModelPrimitive Point3 Pose PoseInFrame Quaternion SceneEntity SceneEntityDeletion
  SceneUpdate SpherePrimitive TextPrimitive TriangleListPrimitive Vector3)
set(proto_dir ${CMAKE_CURRENT_BINARY_DIR}/proto)
set(cpp_dir ${CMAKE_CURRENT_BINARY_DIR}/cpp)
set(proto_files)
set(cpp_files)
foreach(schema IN LISTS foxglove_schemas)
  list(APPEND proto_files ${proto_dir}/foxglove/${schema}.proto)
  list(APPEND cpp_files ${cpp_dir}/foxglove/${schema}.pb.cc ${cpp_dir}/foxglove/${schema}.pb.h)
endforeach()

add_custom_command(OUTPUT ${proto_files}
  COMMAND ${CDPR_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/generate_proto.mjs ${proto_dir}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/generate_proto.mjs ${foxglove_package}
  COMMENT "Generating the Foxglove .proto files from @foxglove/schemas" VERBATIM)
add_custom_command(OUTPUT ${cpp_files}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${cpp_dir}
  COMMAND protobuf::protoc -I ${proto_dir} --cpp_out=${cpp_dir} ${proto_files}
  DEPENDS ${proto_files} protobuf::protoc
  COMMENT "Compiling the Foxglove schemas with protoc" VERBATIM)

add_library(cdpr_foxglove_proto STATIC ${cpp_files})
target_include_directories(cdpr_foxglove_proto SYSTEM PUBLIC ${cpp_dir})
target_link_libraries(cdpr_foxglove_proto PUBLIC protobuf::libprotobuf)
set_target_properties(cdpr_foxglove_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(cdpr::foxglove_proto ALIAS cdpr_foxglove_proto)
