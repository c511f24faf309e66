# sintonia_log: the daemons' diagnostics on stderr (journald priority prefixes, rate limit). Not pure.
add_library(sintonia_log STATIC log.cc)
target_include_directories(sintonia_log PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
sintonia_strict(sintonia_log)
sintonia_gtest(log_test unit log_test.cc)
target_link_libraries(log_test PRIVATE sintonia_log)
