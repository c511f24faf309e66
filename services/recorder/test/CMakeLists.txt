# Recorder tests.
#   unit: pure logic (in-memory sinks)
#   mcap: files written by the recorder, read back by npm's @mcap/core (tests/mcap)
#   e2e:  a real writer process killed with SIGKILL mid-chunk, then recovered
sintonia_gtest(recorder_mcap_test unit mcap_format_test.cc mcap_writer_test.cc)
target_link_libraries(recorder_mcap_test PRIVATE sintonia_recorder_core)

sintonia_gtest(recorder_core_test unit gap_tracker_test.cc log_rate_limiter_test.cc recorder_test.cc dataset_test.cc
  dataset_chunks_test.cc loop_directory_test.cc test_streams.cc)
target_link_libraries(recorder_core_test PRIVATE sintonia_recorder_core sintonia_recorder_cli sintonia_test_support)

# Writes the fixture recordings (+ expected contents as JSON) that the independent reader checks.
add_executable(recorder_mcap_fixtures mcap_fixtures_main.cc test_streams.cc expected_json.cc)
target_link_libraries(recorder_mcap_fixtures PRIVATE sintonia_recorder_io sintonia_json)
sintonia_strict(recorder_mcap_fixtures)

# A writer process for the crash test: records synthetic streams until killed.
add_executable(recorder_crash_writer crash_writer_main.cc test_streams.cc expected_json.cc)
target_link_libraries(recorder_crash_writer PRIVATE sintonia_recorder_io sintonia_json)
sintonia_strict(recorder_crash_writer)

find_program(SINTONIA_NODE node REQUIRED)
set(mcap_check ${PROJECT_SOURCE_DIR}/tests/mcap/check_mcap.js)
set(fixture_dir ${CMAKE_CURRENT_BINARY_DIR}/mcap_fixtures)
add_test(NAME recorder_mcap_independent_reader
  COMMAND sh -c "rm -rf '${fixture_dir}' && '$<TARGET_FILE:recorder_mcap_fixtures>' '${fixture_dir}' && '${SINTONIA_NODE}' '${mcap_check}' '${fixture_dir}' && rm -rf '${fixture_dir}'")
set_tests_properties(recorder_mcap_independent_reader PROPERTIES LABELS "mcap" TIMEOUT 120)

sintonia_gtest(recorder_crash_test e2e crash_test.cc test_streams.cc expected_json.cc)
target_link_libraries(recorder_crash_test PRIVATE sintonia_recorder_io sintonia_json)
target_compile_definitions(recorder_crash_test PRIVATE
  SINTONIA_CRASH_WRITER="$<TARGET_FILE:recorder_crash_writer>"
  SINTONIA_NODE="${SINTONIA_NODE}"
  SINTONIA_MCAP_CHECK="${mcap_check}")
add_dependencies(recorder_crash_test recorder_crash_writer)

sintonia_gtest(recorder_io_test e2e io_test.cc test_streams.cc)
target_link_libraries(recorder_io_test PRIVATE sintonia_recorder_io sintonia_test_support)
target_compile_definitions(recorder_io_test PRIVATE SINTONIA_RECORD_CLI="$<TARGET_FILE:sintonia-record>"
  SINTONIA_NODE="${SINTONIA_NODE}")
add_dependencies(recorder_io_test sintonia-record)
