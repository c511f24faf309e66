# The plantsim daemon: the node in a process.
add_executable(sintonia-plantsim main.cc)
target_link_libraries(sintonia-plantsim PRIVATE sintonia_plantsim_node sintonia_transport sintonia_daemon sintonia_log)
sintonia_strict(sintonia-plantsim)
install(TARGETS sintonia-plantsim RUNTIME DESTINATION bin)
