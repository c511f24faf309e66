# Cross-service tests and the test support library. Each service's own unit tests live beside it.
add_library(sintonia_test_support STATIC support/process.cc support/domain.cc support/json_out.cc)
target_include_directories(sintonia_test_support PUBLIC support)
target_compile_definitions(sintonia_test_support PUBLIC SINTONIA_TEST_BIN_DIR="${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(sintonia_test_support PUBLIC sintonia_wire sintonia_json)
sintonia_strict(sintonia_test_support)

sintonia_gtest(deploy_fleet_test unit fleet/deploy_fleet_test.cc)
target_link_libraries(deploy_fleet_test PRIVATE sintonia_plantsim_node sintonia_controller_config)
target_compile_definitions(deploy_fleet_test PRIVATE SINTONIA_FLEET_CONF="${PROJECT_SOURCE_DIR}/deploy/fleet/fleet.conf")

sintonia_gtest(transport_contract_test unit transport/transport_contract_test.cc)
target_link_libraries(transport_contract_test PRIVATE sintonia_transport_core)

# The pure cores reach neither DDS nor threads nor clocks (docs/architecture.md): checked on the
# real include graph.
add_test(NAME purity_of_cores
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_purity.py ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} services/common/signal services/common/control services/tuner/core
                 services/plantsim/core services/controller/core services/recorder/core
                 services/tuner/campaign)
set_tests_properties(purity_of_cores PROPERTIES LABELS unit)

# The systemd units verify, and each one's `systemd-analyze security` exposure is at most 4.0
# (skipped, exit 77, where systemd-analyze is missing).
add_test(NAME systemd_units COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/systemd/verify.sh)
set_tests_properties(systemd_units PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

# The host inventory generator (deploy/hosts/sintonia-hosts): what it writes, what it refuses.
add_test(NAME sintonia_hosts COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/hosts/sintonia_hosts_test.sh)
set_tests_properties(sintonia_hosts PROPERTIES LABELS unit)

# The PKI script (deploy/security/sintonia-pki): layout, signatures, re-runs, revocation, bad names.
add_test(NAME pki COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/security/pki_test.sh)
set_tests_properties(pki PROPERTIES LABELS unit SKIP_RETURN_CODE 77)

if(SINTONIA_WITH_DDS)
  add_executable(wire_probe transport/wire_probe.cc)
  target_link_libraries(wire_probe PRIVATE sintonia_transport sintonia_test_support)
  sintonia_strict(wire_probe)

  sintonia_gtest(dds_wire_test dds transport/dds_wire_test.cc)
  target_link_libraries(dds_wire_test PRIVATE sintonia_test_support sintonia_transport_core)
  add_dependencies(dds_wire_test wire_probe)

  sintonia_gtest(request_reply_dds_test dds transport/request_reply_dds_test.cc)
  target_link_libraries(request_reply_dds_test PRIVATE sintonia_transport sintonia_test_support)

  # The recorder daemon as a process, fed over DDS; its files also read by npm's @mcap/core.
  sintonia_gtest(recorder_daemon_test e2e e2e/recorder/recorder_daemon_test.cc
                 ${PROJECT_SOURCE_DIR}/services/recorder/test/expected_json.cc)
  target_include_directories(recorder_daemon_test PRIVATE ${PROJECT_SOURCE_DIR}/services/recorder/test)
  target_link_libraries(recorder_daemon_test PRIVATE sintonia_recorder_node sintonia_test_support)
  target_compile_definitions(recorder_daemon_test PRIVATE SINTONIA_RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>"
                             SINTONIA_NODE="${SINTONIA_NODE}" SINTONIA_MCAP_CHECK="${PROJECT_SOURCE_DIR}/tests/mcap/check_mcap.js")
  add_dependencies(recorder_daemon_test sintonia-recorder)

  # kill -9 of the recorder at random moments while samples flow, then restarts: every file
  # recoverable, every lost sample counted in the files. 5 kills in e2e, 100 in the soak run.
  add_executable(sample_loop e2e/recorder/sample_loop.cc)
  target_link_libraries(sample_loop PRIVATE sintonia_transport)
  sintonia_strict(sample_loop)
  sintonia_gtest(recorder_kill_test e2e e2e/recorder/recorder_kill_test.cc)
  target_link_libraries(recorder_kill_test PRIVATE sintonia_recorder_node sintonia_test_support)
  target_compile_definitions(recorder_kill_test PRIVATE SINTONIA_RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>"
                             SINTONIA_RECORD_CLI="$<TARGET_FILE:sintonia-record>" SINTONIA_SAMPLE_LOOP="$<TARGET_FILE:sample_loop>")
  add_dependencies(recorder_kill_test sintonia-recorder sintonia-record sample_loop)
  add_test(NAME recorder_kill_soak COMMAND recorder_kill_test)
  set_tests_properties(recorder_kill_soak PROPERTIES LABELS soak ENVIRONMENT SINTONIA_SOAK=1 TIMEOUT 3600)

  # An attacker's or an observer's attempts on a secured system, as a process (security_e2e_test).
  add_executable(security_probe security/security_probe.cc)
  target_link_libraries(security_probe PRIVATE sintonia_transport)
  sintonia_strict(security_probe)

  # DDS Security material (deploy/security): made by the shipped script, then broken.
  sintonia_gtest(security_material_test dds security/security_material_test.cc)
  target_link_libraries(security_material_test PRIVATE sintonia_transport_security sintonia_test_support)
  target_compile_definitions(security_material_test PRIVATE
    SINTONIA_PKI="${PROJECT_SOURCE_DIR}/deploy/security/sintonia-pki"
    SINTONIA_RECORDER_BIN="$<TARGET_FILE:sintonia-recorder>" SINTONIA_CLI_BIN="$<TARGET_FILE:sintonia>")
  add_dependencies(security_material_test sintonia-recorder sintonia sintonia-gains)

  sintonia_gtest(transport_errors_test dds transport/transport_errors_test.cc)
  target_link_libraries(transport_errors_test PRIVATE sintonia_transport sintonia_test_support)
  # Issue 18: a ground station and two vehicles in network namespaces, configured by
  # deploy/hosts/sintonia-hosts, tune the demo cascade (root only; skipped, exit 77, otherwise).
  set(hosts_test bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/hosts/hosts_test.sh $<TARGET_FILE:sintonia-plantsim>
      $<TARGET_FILE:sintonia-controller> $<TARGET_FILE:sintonia-recorder> $<TARGET_FILE:sintonia-tuner>
      $<TARGET_FILE:sintonia>)
  add_test(NAME hosts_e2e COMMAND ${hosts_test} short)
  set_tests_properties(hosts_e2e PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 600)
  add_test(NAME hosts_soak COMMAND ${hosts_test} soak)
  set_tests_properties(hosts_soak PROPERTIES LABELS soak SKIP_RETURN_CODE 77 TIMEOUT 3600)
  add_subdirectory(e2e/loops)
  add_subdirectory(e2e/tuner)
  add_subdirectory(package)
endif()
