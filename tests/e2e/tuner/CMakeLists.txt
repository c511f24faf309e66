# The tuner daemon end to end: plantsim + controller + recorder + tuner as processes, jobs sent
# with `sintonia tune` through the front end.
sintonia_gtest(tuner_e2e_test e2e tuner_e2e_test.cc)
target_link_libraries(tuner_e2e_test PRIVATE sintonia_test_support sintonia_transport)
# The loop tests' process harness (TempDir, Fleet, GainStateWatch).
target_include_directories(tuner_e2e_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e/loops)
target_compile_definitions(tuner_e2e_test PRIVATE
  SINTONIA_CLI_BIN="$<TARGET_FILE:sintonia>"
  PLANTSIM_BIN="$<TARGET_FILE:sintonia-plantsim>"
  CONTROLLER_BIN="$<TARGET_FILE:sintonia-controller>"
  RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>"
  TUNER_BIN="$<TARGET_FILE:sintonia-tuner>")
add_dependencies(tuner_e2e_test sintonia sintonia-tune sintonia-watch sintonia-jobs sintonia-abort sintonia-approve
  sintonia-reject sintonia-plantsim sintonia-controller sintonia-recorder sintonia-tuner)

# The UPS recipe over DDS (each vendor): the half-bridge in lockstep at 21.6 kHz. Its own
# discovery for a longer timeout: the job simulates about 8.4 s of trials and their pauses.
add_executable(ups_job_test ups_job_test.cc)
target_link_libraries(ups_job_test PRIVATE GTest::gtest_main sintonia_test_support sintonia_transport)
sintonia_strict(ups_job_test)
gtest_discover_tests(ups_job_test PROPERTIES LABELS e2e TIMEOUT 1800 DISCOVERY_TIMEOUT 60)
target_include_directories(ups_job_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e/loops)
target_compile_definitions(ups_job_test PRIVATE
  SINTONIA_CLI_BIN="$<TARGET_FILE:sintonia>"
  RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>"
  TUNER_BIN="$<TARGET_FILE:sintonia-tuner>"
  PLANTSIM_BIN="$<TARGET_FILE:sintonia-plantsim>"
  CONTROLLER_BIN="$<TARGET_FILE:sintonia-controller>")
add_dependencies(ups_job_test sintonia sintonia-tune sintonia-gains sintonia-plantsim sintonia-controller
  sintonia-recorder sintonia-tuner)
