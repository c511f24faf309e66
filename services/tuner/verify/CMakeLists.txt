# sintonia_tuner_verify: the tuner's safety pieces, pure (std + Eigen): data-quality gate,
# candidate validation (controller core checks), independent ARX verification, guarded-trial
# monitor and the UPS RMS envelopes.
add_library(sintonia_tuner_verify STATIC
  src/data_quality.cc
  src/candidate.cc
  src/verification.cc
  src/guard.cc)
target_include_directories(sintonia_tuner_verify PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_tuner_verify PUBLIC sintonia_signal sintonia_controller_core Eigen3::Eigen)
sintonia_strict(sintonia_tuner_verify)

sintonia_gtest(tuner_verify_test unit
  test/data_quality_test.cc
  test/verification_test.cc
  test/guard_test.cc)
target_link_libraries(tuner_verify_test PRIVATE sintonia_tuner_verify sintonia_vrft_sim)
