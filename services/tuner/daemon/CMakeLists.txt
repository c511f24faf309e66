# The tuner daemon: the node in a process.
add_executable(sintonia-tuner main.cc)
target_link_libraries(sintonia-tuner PRIVATE sintonia_tuner_node sintonia_daemon sintonia_log sintonia_text)
sintonia_strict(sintonia-tuner)
install(TARGETS sintonia-tuner RUNTIME DESTINATION bin)
