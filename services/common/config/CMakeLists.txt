# sintonia_config: the one reader of `key = value` files ([type id] sections, comments, typed
# values, unused keys), with errors "FILE:LINE: [section] key: problem". Pure std.
add_library(sintonia_config STATIC src/config_file.cc)
target_include_directories(sintonia_config PUBLIC include)
target_link_libraries(sintonia_config PRIVATE sintonia_text)
sintonia_strict(sintonia_config)

sintonia_gtest(config_file_test unit test/config_file_test.cc)
target_link_libraries(config_file_test PRIVATE sintonia_config)
