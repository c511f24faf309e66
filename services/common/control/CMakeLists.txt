# Pure controller classes (std + Eigen), shared by the tuner and the controller service.
add_library(sintonia_control STATIC
  src/controller.cc
  src/lpv_controller.cc)
target_include_directories(sintonia_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_control PUBLIC sintonia_signal Eigen3::Eigen)
sintonia_strict(sintonia_control)

sintonia_gtest(control_test unit test/controller_test.cc)
target_link_libraries(control_test PRIVATE sintonia_control)
