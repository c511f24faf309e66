# Pure discrete-time signal math (std + Eigen): transfer functions, filtering, filter design.
add_library(sintonia_signal STATIC
  src/polynomial.cc
  src/transfer_function.cc
  src/filter.cc)
target_sources(sintonia_signal PUBLIC FILE_SET HEADERS BASE_DIRS include FILES
  include/sintonia/signal/polynomial.h
  include/sintonia/signal/transfer_function.h
  include/sintonia/signal/filter.h)
# The headers use C++20 (std::span): a consumer of the installed library compiles as C++20 too.
target_compile_features(sintonia_signal PUBLIC cxx_std_20)
target_link_libraries(sintonia_signal PUBLIC Eigen3::Eigen)
sintonia_strict(sintonia_signal)
# Installed for other projects as Sintonia::signal (the top-level CMakeLists.txt exports it).
set_target_properties(sintonia_signal PROPERTIES EXPORT_NAME signal)
install(TARGETS sintonia_signal EXPORT SintoniaTargets ARCHIVE DESTINATION lib FILE_SET HEADERS DESTINATION include)

sintonia_gtest(signal_test unit test/transfer_function_test.cc test/filter_test.cc)
target_link_libraries(signal_test PRIVATE sintonia_signal)
