# libFuzzer harnesses of every parser that takes outside bytes (SINTONIA_FUZZ=ON, clang). Built
# and run by tests/fuzz/run.sh; `sintonia_fuzzers` builds them all.
add_custom_target(sintonia_fuzzers)

# The binary formats' seed inputs, made by the project's own writers.
add_library(sintonia_fuzz_seeds STATIC seeds.cc)
target_include_directories(sintonia_fuzz_seeds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sintonia_fuzz_seeds PUBLIC sintonia_recorder_core sintonia_controller_store sintonia_tuner_journal)
sintonia_strict(sintonia_fuzz_seeds)
add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE sintonia_fuzz_seeds)
sintonia_strict(fuzz_seeds)
add_dependencies(sintonia_fuzzers fuzz_seeds)

function(sintonia_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE ${ARGN})
  sintonia_strict(${name})
  add_dependencies(sintonia_fuzzers ${name})
endfunction()

sintonia_fuzzer(fuzz_mcap sintonia_recorder_core)
sintonia_fuzzer(fuzz_journal sintonia_tuner_journal)
sintonia_fuzzer(fuzz_gain_store sintonia_controller_store sintonia_text)
sintonia_fuzzer(fuzz_fleet_file sintonia_fleet sintonia_controller_config sintonia_plantsim_node)
sintonia_fuzzer(fuzz_design_spec sintonia_tuner_cli)
sintonia_fuzzer(fuzz_csv sintonia_tuner_cli)
sintonia_fuzzer(fuzz_campaign_journal sintonia_campaign)
sintonia_fuzzer(fuzz_dataset_chunks sintonia_recorder_core)
sintonia_fuzzer(fuzz_requests sintonia_fuzz_seeds sintonia_controller_config sintonia_controller_host
                sintonia_tuner_job)
