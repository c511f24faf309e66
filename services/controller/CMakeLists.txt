# The controller service: a pure core (gain sets, experiments, loop core, cascades), the durable
# gain store, and (with DDS) the daemon that hosts many loops.

# Pure core: std + Eigen + the shared control classes. No DDS, no clocks, no threads.
add_library(sintonia_controller_core STATIC
  core/src/gain_set.cc
  core/src/loop_spec.cc
  core/src/gain_book.cc
  core/src/structure_check.cc
  core/src/controller_factory.cc
  core/src/excitation.cc
  core/src/experiment_supervisor.cc
  core/src/loop_core.cc
  core/src/cascade.cc
  core/src/experiment_design.cc
  core/src/wire_design.cc)
target_include_directories(sintonia_controller_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_link_libraries(sintonia_controller_core PUBLIC Eigen3::Eigen sintonia_signal sintonia_control sintonia_wire
  PRIVATE sintonia_text)
sintonia_strict(sintonia_controller_core)

# The node's hand-over of committed sets to the loop thread (std::atomic; not part of the core).
add_library(sintonia_controller_mailbox INTERFACE)
target_include_directories(sintonia_controller_mailbox INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/mailbox/include)
target_link_libraries(sintonia_controller_mailbox INTERFACE sintonia_controller_core)

# Durable store of committed gain history (POSIX file I/O).
add_library(sintonia_controller_store STATIC
  store/src/gain_store.cc)
target_include_directories(sintonia_controller_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/store/include)
target_link_libraries(sintonia_controller_store PUBLIC sintonia_controller_core PRIVATE sintonia_text)
sintonia_strict(sintonia_controller_store)

sintonia_gtest(controller_core_test unit
  test/excitation_test.cc
  test/experiment_supervisor_test.cc
  test/gain_book_test.cc
  test/structure_check_test.cc
  test/loop_core_test.cc
  test/cascade_test.cc
  test/experiment_design_test.cc)
target_link_libraries(controller_core_test PRIVATE sintonia_controller_core)

# The atomicity test runs a writer thread against the stepping loop.
sintonia_gtest(controller_atomicity_test unit test/atomicity_test.cc)
target_link_libraries(controller_atomicity_test PRIVATE sintonia_controller_mailbox)

sintonia_gtest(controller_store_test unit test/gain_store_test.cc)
target_link_libraries(controller_store_test PRIVATE sintonia_controller_store)

# kill -9 durability: a real process using the store and the gain book, killed mid-run (label e2e).
add_executable(controller_durability_probe test/durability_probe.cc)
target_link_libraries(controller_durability_probe PRIVATE sintonia_controller_store)
sintonia_strict(controller_durability_probe)
sintonia_gtest(controller_durability_test e2e test/durability_test.cc)
target_compile_definitions(controller_durability_test PRIVATE
  DURABILITY_PROBE="$<TARGET_FILE:controller_durability_probe>")
add_dependencies(controller_durability_test controller_durability_probe)

# Transport-free daemon logic: many loops, gain and experiment commands, persistence, hand-over
# to the loop threads. The DDS node is a thin shell over it.
add_library(sintonia_controller_host STATIC
  host/src/loop_host.cc
  host/src/quad_roll_host.cc)
target_include_directories(sintonia_controller_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/host/include)
target_link_libraries(sintonia_controller_host PUBLIC sintonia_controller_core sintonia_controller_store
  sintonia_controller_mailbox)
sintonia_strict(sintonia_controller_host)

sintonia_gtest(controller_host_test unit test/loop_host_test.cc test/quad_roll_host_test.cc)
target_link_libraries(controller_host_test PRIVATE sintonia_controller_host)

# Real-time contract: no allocation in LoopCore::step (replaces the global operator new).
sintonia_gtest(controller_realtime_test unit test/realtime_test.cc)
target_link_libraries(controller_realtime_test PRIVATE sintonia_controller_mailbox)
# GCC 12 flags the replaced global new/delete pair (malloc/free) as mismatched; it is the replacement.
target_compile_options(controller_realtime_test PRIVATE -Wno-mismatched-new-delete)

# Step cost per structure (not a test): controller_bench --benchmark_min_time=0.2
add_executable(controller_bench bench/loop_core_bench.cc)
target_link_libraries(controller_bench PRIVATE sintonia_controller_core benchmark::benchmark)
sintonia_strict(controller_bench)
# A durable commit with and without its request record (not a test): controller_commit_bench
add_executable(controller_commit_bench bench/commit_bench.cc)
target_link_libraries(controller_commit_bench PRIVATE sintonia_controller_host benchmark::benchmark)
sintonia_strict(controller_commit_bench)
add_subdirectory(config)
add_subdirectory(cli)
add_subdirectory(node)
if(SINTONIA_WITH_DDS)
  add_subdirectory(daemon)
endif()
