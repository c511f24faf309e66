# Protobuf schemas (recordings, journals), generated at build time into the build tree.
# Module-mode FindProtobuf (found at the top level) provides protobuf_generate_cpp.
protobuf_generate_cpp(sintonia_proto_srcs sintonia_proto_hdrs recording.proto journal.proto)

add_library(sintonia_proto STATIC ${sintonia_proto_srcs} ${sintonia_proto_hdrs})
# Generated headers are included as "recording.pb.h".
target_include_directories(sintonia_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(sintonia_proto PUBLIC protobuf::libprotobuf)
set_target_properties(sintonia_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
