# The tuner daemon end to end: plantsim + controller + recorder + tuner as processes, jobs sent
# with `sintonia tune` through the front end (fixture: tuner_system.h).
function(sintonia_tuner_e2e name)
  sintonia_gtest(${name} e2e ${name}.cc)
  target_link_libraries(${name} PRIVATE sintonia_test_support sintonia_transport sintonia_text)
  # The loop tests' process harness (TempDir, Fleet, GainStateWatch, SampleRecorder).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e/loops)
  target_compile_definitions(${name} PRIVATE
    SINTONIA_CLI_BIN="$<TARGET_FILE:sintonia>"
    PLANTSIM_BIN="$<TARGET_FILE:sintonia-plantsim>"
    CONTROLLER_BIN="$<TARGET_FILE:sintonia-controller>"
    RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>"
    TUNER_BIN="$<TARGET_FILE:sintonia-tuner>"
    SINTONIA_DEMO_FLEET="${PROJECT_SOURCE_DIR}/deploy/fleet/demo_tuning.conf")
  add_dependencies(${name} sintonia sintonia-tune sintonia-watch sintonia-jobs sintonia-abort sintonia-approve
    sintonia-reject sintonia-gains sintonia-plantsim sintonia-controller sintonia-recorder sintonia-tuner)
endfunction()

sintonia_tuner_e2e(tuner_e2e_test)
# Issue 6's safety cases: a dangerous job refused, abort mid-experiment, bad requests.
sintonia_tuner_e2e(safety_e2e_test)
# The UPS recipe over DDS (each vendor): the half-bridge in lockstep at 21.6 kHz.
sintonia_tuner_e2e(ups_job_test)
# Issue 6's CSTR case over DDS (each vendor): the LPV job against the LTI PID job, two identical CSTRs.
sintonia_tuner_e2e(cstr_job_test)
target_link_libraries(cstr_job_test PRIVATE sintonia_plantsim_core)
# Issue 16's commit protocol under attack and faults (each vendor): a rogue stager, kill -9 after a
# commit, request bursts, a full disk under the journal. The long runs are the soak test.
sintonia_tuner_e2e(commit_protocol_test)
add_test(NAME commit_protocol_soak COMMAND commit_protocol_test)
set_tests_properties(commit_protocol_soak PROPERTIES LABELS soak ENVIRONMENT SINTONIA_SOAK=1 TIMEOUT 10800)
# Issue 16: the demo cascade on fleets of 2 and 10 copies of the demo quadcopter, against one.
sintonia_tuner_e2e(fleet_cascade_test)
add_test(NAME fleet_cascade_soak COMMAND fleet_cascade_test)
set_tests_properties(fleet_cascade_soak PROPERTIES LABELS soak ENVIRONMENT SINTONIA_SOAK=1 TIMEOUT 10800)
# Issue 18: 50 jobs at once on 50 assets, against a lone job (each vendor).
sintonia_tuner_e2e(many_jobs_test)
target_link_libraries(many_jobs_test PRIVATE sintonia_tune_args)
# Issue 17: DDS Security end to end on each vendor and mixed (the PKI from deploy/security).
sintonia_tuner_e2e(security_e2e_test)
target_compile_definitions(security_e2e_test PRIVATE SINTONIA_PKI="${PROJECT_SOURCE_DIR}/deploy/security/sintonia-pki"
                           SECURITY_PROBE_BIN="$<TARGET_FILE:security_probe>")
add_dependencies(security_e2e_test security_probe)
# Issue 18: `sintonia campaign` over 10 rate loops: canary, waves, the failure budget, the failing
# wave rolled back, and a resume from the journal.
sintonia_tuner_e2e(campaign_e2e_test)
add_dependencies(campaign_e2e_test sintonia-campaign)
