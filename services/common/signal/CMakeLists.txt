# Pure discrete-time signal math (std + Eigen): transfer functions, filtering, filter design.
add_library(sintonia_signal STATIC
  src/polynomial.cc
  src/transfer_function.cc
  src/filter.cc)
target_include_directories(sintonia_signal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_signal PUBLIC Eigen3::Eigen)
sintonia_strict(sintonia_signal)

sintonia_gtest(signal_test unit test/transfer_function_test.cc test/filter_test.cc)
target_link_libraries(signal_test PRIVATE sintonia_signal)
