# The fleet file: `[type id ...]` sections of `key = value` lines (sintonia_config), read by every
# daemon that serves a fleet (plantsim, controller, tuner), with errors naming file, line and key.
add_library(sintonia_fleet STATIC src/fleet_file.cc)
target_include_directories(sintonia_fleet PUBLIC include)
target_link_libraries(sintonia_fleet PUBLIC sintonia_config)
sintonia_strict(sintonia_fleet)

sintonia_gtest(fleet_file_test unit test/fleet_file_test.cc)
target_link_libraries(fleet_file_test PRIVATE sintonia_fleet)
