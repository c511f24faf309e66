# Pure plant cores (std + Eigen + sintonia_signal): no transport, no clocks, no threads.
add_library(sintonia_plantsim_core STATIC
  src/check.cc
  src/gaussian_noise.cc
  src/profiles.cc
  src/quad_roll_axis.cc
  src/ups_inverter.cc
  src/lpv_plant.cc
  src/cstr.cc
  src/cstr_experiments.cc
  src/real_time_schedule.cc
  src/lockstep_stepper.cc
  src/latency_histogram.cc
  src/plant_host.cc)
target_include_directories(sintonia_plantsim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_plantsim_core PUBLIC Eigen3::Eigen sintonia_signal PRIVATE sintonia_text)
sintonia_strict(sintonia_plantsim_core)

sintonia_gtest(plantsim_core_test unit
  test/quad_roll_axis_test.cc
  test/quad_closed_loop_test.cc
  test/ups_inverter_test.cc
  test/lpv_plant_test.cc
  test/lpv_closed_loop_test.cc
  test/cstr_test.cc
  test/cstr_closed_loop_test.cc
  test/cstr_experiments_test.cc
  test/profiles_test.cc
  test/gaussian_noise_test.cc
  test/real_time_schedule_test.cc
  test/lockstep_stepper_test.cc
  test/latency_histogram_test.cc
  test/plant_host_test.cc)
target_link_libraries(plantsim_core_test PRIVATE sintonia_plantsim_core)

# Its own executable: it replaces the global operator new to count allocations.
sintonia_gtest(plantsim_no_allocation_test unit test/no_allocation_test.cc)
target_link_libraries(plantsim_no_allocation_test PRIVATE sintonia_plantsim_core)

# Not a test: `plantsim_core_bench --benchmark_min_time=0.05` prints the cost of one step per plant.
add_executable(plantsim_core_bench bench/plant_step_bench.cc)
target_link_libraries(plantsim_core_bench PRIVATE sintonia_plantsim_core benchmark::benchmark)
sintonia_strict(plantsim_core_bench)
