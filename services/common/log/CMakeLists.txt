# sintonia_log: the daemons' diagnostics on stderr (journald priority prefixes, rate limit). Not pure.
add_library(sintonia_log STATIC src/log.cc)
target_include_directories(sintonia_log PUBLIC include)
target_link_libraries(sintonia_log PRIVATE sintonia_wall_clock)
sintonia_strict(sintonia_log)
sintonia_gtest(log_test unit test/log_test.cc)
target_link_libraries(log_test PRIVATE sintonia_log)
