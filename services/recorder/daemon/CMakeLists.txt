# The recorder daemon: a thin DDS shell around the pure Recorder (core/) and the POSIX files (io/).
add_library(sintonia_recorder_node STATIC recorder_node.cc)
target_include_directories(sintonia_recorder_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sintonia_recorder_node PUBLIC sintonia_recorder_core sintonia_recorder_io sintonia_transport)
sintonia_strict(sintonia_recorder_node)

add_executable(sintonia-recorder recorder_main.cc)
target_link_libraries(sintonia-recorder PRIVATE sintonia_recorder_node)
sintonia_strict(sintonia-recorder)
install(TARGETS sintonia-recorder RUNTIME DESTINATION bin)
