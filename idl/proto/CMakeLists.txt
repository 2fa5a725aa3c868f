# Protobuf schemas: the cell configuration (cell.proto) and the HMI channels (hmi.proto).
file(GLOB proto_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
add_library(cdpr_proto STATIC ${proto_files})
protobuf_generate(TARGET cdpr_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/cdpr/proto)
target_include_directories(cdpr_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(cdpr_proto PUBLIC protobuf::libprotobuf)
set_target_properties(cdpr_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(cdpr::proto ALIAS cdpr_proto)

# The FileDescriptorSet of every schema, advertised by the gateway and read by recordings.
set(descriptor_set ${CMAKE_CURRENT_BINARY_DIR}/cdpr.fds)
add_custom_command(OUTPUT ${descriptor_set}
  COMMAND protobuf::protoc --include_imports --descriptor_set_out=${descriptor_set}
          -I ${CMAKE_CURRENT_SOURCE_DIR} ${proto_files}
  DEPENDS ${proto_files} VERBATIM)
add_custom_target(cdpr_proto_descriptor ALL DEPENDS ${descriptor_set})
set(CDPR_PROTO_DESCRIPTOR_SET ${descriptor_set} CACHE INTERNAL "FileDescriptorSet of idl/proto")

# cell.proto with its comments (SourceCodeInfo), for `cdpr cell-reference` (the cell file reference
# in docs/cell-file.md is generated from it; tests/cli checks the checked-in copy is current).
set(cell_docs_set ${CMAKE_CURRENT_BINARY_DIR}/cell_docs.fds)
add_custom_command(OUTPUT ${cell_docs_set}
  COMMAND protobuf::protoc --include_source_info --descriptor_set_out=${cell_docs_set}
          -I ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/cell.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cell.proto VERBATIM)
add_custom_target(cdpr_cell_docs_descriptor ALL DEPENDS ${cell_docs_set})
set(CDPR_CELL_DOCS_DESCRIPTOR ${cell_docs_set} CACHE INTERNAL "cell.proto with comments")
