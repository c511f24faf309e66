# The recorder daemon: a thin DDS shell around the pure Recorder (core/) and the POSIX files (io/).
add_library(sintonia_recorder_node STATIC recorder_node.cc)
target_include_directories(sintonia_recorder_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sintonia_recorder_node PUBLIC sintonia_recorder_core sintonia_recorder_io sintonia_transport
  PRIVATE sintonia_text sintonia_wall_clock sintonia_log)
sintonia_strict(sintonia_recorder_node)

add_executable(sintonia-recorder recorder_main.cc)
target_link_libraries(sintonia-recorder PRIVATE sintonia_recorder_node sintonia_daemon sintonia_log)
sintonia_strict(sintonia-recorder)
install(TARGETS sintonia-recorder RUNTIME DESTINATION bin)

add_executable(bench_recorder_dds bench/bench_recorder_dds.cc)
target_link_libraries(bench_recorder_dds PRIVATE sintonia_transport sintonia_test_support)
target_compile_definitions(bench_recorder_dds PRIVATE SINTONIA_RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>")
add_dependencies(bench_recorder_dds sintonia-recorder)
sintonia_strict(bench_recorder_dds)
