# Protobuf schemas (recordings, journals) are pure and always built.
add_subdirectory(proto)
