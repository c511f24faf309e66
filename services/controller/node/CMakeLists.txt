# The controller node: the thin transport shell over LoopHost.
add_library(sintonia_controller_node STATIC src/controller_node.cc src/loop_side.cc src/sample_stream.cc
  src/commands.cc)
target_include_directories(sintonia_controller_node PUBLIC include)
target_link_libraries(sintonia_controller_node PUBLIC sintonia_controller_config sintonia_transport_core
  PRIVATE sintonia_wall_clock sintonia_log)
sintonia_strict(sintonia_controller_node)
