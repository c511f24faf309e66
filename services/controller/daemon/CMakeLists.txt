# The controller daemon: the node in a process.
add_executable(sintonia-controller main.cc)
target_link_libraries(sintonia-controller PRIVATE sintonia_controller_node sintonia_transport sintonia_daemon sintonia_log)
sintonia_strict(sintonia-controller)
install(TARGETS sintonia-controller RUNTIME DESTINATION bin)
