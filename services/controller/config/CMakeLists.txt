# The controller's fleet-file sections as hosted-loop configurations (transport-free; the tuner
# reads them too).
add_library(sintonia_controller_config STATIC src/controller_config.cc)
target_include_directories(sintonia_controller_config PUBLIC include)
target_link_libraries(sintonia_controller_config PUBLIC sintonia_controller_host sintonia_fleet)
sintonia_strict(sintonia_controller_config)

sintonia_gtest(controller_config_test unit test/controller_config_test.cc)
target_link_libraries(controller_config_test PRIVATE sintonia_controller_config)
