# sintonia_tuner_job: the tuner's job engine (functional core: events in, actions out), its
# recipes and the journal replay. Pure: std, Eigen and the wire structs; no transport, no clock.
add_library(sintonia_tuner_job STATIC
  src/recipe.cc
  src/step_design.cc
  src/job_engine.cc
  src/job_helpers.cc
  src/job_lifecycle.cc
  src/tune_step.cc
  src/validate_step.cc
  src/journal_replay.cc)
target_include_directories(sintonia_tuner_job PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_tuner_job PUBLIC sintonia_tuner_verify sintonia_vrft sintonia_controller_core
                      sintonia_wire PRIVATE sintonia_text)
sintonia_strict(sintonia_tuner_job)

# sintonia_tuner_journal: the journal file (length-delimited protobuf records, fsync). Not pure.
add_library(sintonia_tuner_journal STATIC src/journal_file.cc)
target_include_directories(sintonia_tuner_journal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_tuner_journal PUBLIC sintonia_tuner_job sintonia_proto)
sintonia_strict(sintonia_tuner_journal)

sintonia_gtest(tuner_job_test unit
  test/engine_test.cc
  test/recipe_test.cc
  test/lpv_recipe_test.cc
  test/lpv_cstr_recipe_test.cc
  test/ups_recipe_test.cc)
target_link_libraries(tuner_job_test PRIVATE sintonia_tuner_job sintonia_vrft_sim)

sintonia_gtest(tuner_journal_test unit test/journal_test.cc)
target_link_libraries(tuner_journal_test PRIVATE sintonia_tuner_journal)

# The offline CLI's design path and the job engine's, on the same data and design.
sintonia_gtest(design_parity_test unit test/design_parity_test.cc)
target_link_libraries(design_parity_test PRIVATE sintonia_tuner_job sintonia_tuner_cli sintonia_test_support)
