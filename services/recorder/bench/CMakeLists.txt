# Sustained-ingest benchmark of the recorder core on real files (see bench_recorder.cc).
add_executable(bench_recorder bench_recorder.cc)
target_link_libraries(bench_recorder PRIVATE sintonia_recorder_io)
sintonia_strict(bench_recorder)
