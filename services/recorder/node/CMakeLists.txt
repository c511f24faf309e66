# The recorder node: a thin DDS shell around the pure Recorder (core/) and the POSIX files (io/).
add_library(sintonia_recorder_node STATIC src/recorder_node.cc src/dataset_client.cc)
target_include_directories(sintonia_recorder_node PUBLIC include)
target_link_libraries(sintonia_recorder_node PUBLIC sintonia_recorder_core sintonia_recorder_io sintonia_transport
  PRIVATE sintonia_text sintonia_wall_clock sintonia_log)
sintonia_strict(sintonia_recorder_node)
