# Process-level tests of the plantsim and controller daemons over DDS, and the loop benchmark.
set(_loops_defs
  PLANTSIM_BIN="$<TARGET_FILE:sintonia-plantsim>"
  CONTROLLER_BIN="$<TARGET_FILE:sintonia-controller>"
  SINTONIA_FLEET_CONF="${PROJECT_SOURCE_DIR}/deploy/fleet/fleet.conf")

# Closed loops over each vendor and mixed (Interop), sample for sample against the in-process twin.
sintonia_gtest(loops_lockstep_test dds lockstep_match_test.cc)
target_link_libraries(loops_lockstep_test PRIVATE sintonia_test_support sintonia_transport
  sintonia_plantsim_node sintonia_controller_node)
target_compile_definitions(loops_lockstep_test PRIVATE ${_loops_defs})
add_dependencies(loops_lockstep_test sintonia-plantsim sintonia-controller)

# Flight-mode switches of the quadcopter cascade mid-run, against the pure cascade (label e2e).
sintonia_gtest(loops_mode_test e2e mode_switch_test.cc)
target_link_libraries(loops_mode_test PRIVATE sintonia_test_support sintonia_transport
  sintonia_plantsim_node sintonia_controller_node)
target_compile_definitions(loops_mode_test PRIVATE ${_loops_defs})
add_dependencies(loops_mode_test sintonia-plantsim sintonia-controller)

# Whole-system scenarios: atomicity, durability, experiments, bad input, bad configuration.
sintonia_gtest(loops_e2e_test e2e loops_e2e_test.cc)
target_link_libraries(loops_e2e_test PRIVATE sintonia_test_support sintonia_transport)
target_compile_definitions(loops_e2e_test PRIVATE ${_loops_defs})
add_dependencies(loops_e2e_test sintonia-plantsim sintonia-controller)

# Not a test: bench_loops [--steps N] [--pings N] [--realtime-s S] [--cpu-latency-us US]
add_executable(bench_loops bench_loops.cc)
target_link_libraries(bench_loops PRIVATE sintonia_test_support sintonia_transport sintonia_daemon)
target_include_directories(bench_loops PRIVATE ${PROJECT_SOURCE_DIR}/services/common/transport/bench)
target_compile_definitions(bench_loops PRIVATE ${_loops_defs} BENCH_TRANSPORT_BIN="$<TARGET_FILE:bench_transport>")
add_dependencies(bench_loops sintonia-plantsim sintonia-controller bench_transport)
sintonia_strict(bench_loops)
