# Pure controller classes (std + Eigen), shared by the tuner and the controller service.
add_library(sintonia_control STATIC
  src/controller.cc
  src/lpv_controller.cc)
target_sources(sintonia_control PUBLIC FILE_SET HEADERS BASE_DIRS include FILES
  include/sintonia/control/controller.h
  include/sintonia/control/lpv_controller.h)
target_link_libraries(sintonia_control PUBLIC sintonia_signal Eigen3::Eigen)
sintonia_strict(sintonia_control)
# Installed for other projects as Sintonia::control (the top-level CMakeLists.txt exports it).
set_target_properties(sintonia_control PROPERTIES EXPORT_NAME control)
install(TARGETS sintonia_control EXPORT SintoniaTargets ARCHIVE DESTINATION lib FILE_SET HEADERS DESTINATION include)

sintonia_gtest(control_test unit test/controller_test.cc)
target_link_libraries(control_test PRIVATE sintonia_control)
