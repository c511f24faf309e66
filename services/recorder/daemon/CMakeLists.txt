# The recorder daemon (the node in a process) and its sustained-ingest bench over DDS.
add_executable(sintonia-recorder main.cc)
target_link_libraries(sintonia-recorder PRIVATE sintonia_recorder_node sintonia_daemon sintonia_log)
sintonia_strict(sintonia-recorder)
install(TARGETS sintonia-recorder RUNTIME DESTINATION bin)

add_executable(bench_recorder_dds bench/bench_recorder_dds.cc)
target_link_libraries(bench_recorder_dds PRIVATE sintonia_transport sintonia_test_support)
target_compile_definitions(bench_recorder_dds PRIVATE SINTONIA_RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>")
add_dependencies(bench_recorder_dds sintonia-recorder)
sintonia_strict(bench_recorder_dds)

# Dataset transfer over DDS against building it from the local files (issue 18).
add_executable(bench_dataset_dds bench/bench_dataset_dds.cc)
target_link_libraries(bench_dataset_dds PRIVATE sintonia_recorder_node sintonia_test_support)
target_compile_definitions(bench_dataset_dds PRIVATE SINTONIA_RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>")
add_dependencies(bench_dataset_dds sintonia-recorder)
sintonia_strict(bench_dataset_dds)
