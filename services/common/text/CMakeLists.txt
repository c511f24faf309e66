# sintonia_text: trim, shortest numbers, hex (pure std, the cores use it).
# sintonia_wall_clock: wall_ns(), for the shells only (the cores take time as an argument).
add_library(sintonia_text STATIC src/text.cc)
target_include_directories(sintonia_text PUBLIC include)
sintonia_strict(sintonia_text)
add_library(sintonia_wall_clock STATIC src/wall_clock.cc)
target_include_directories(sintonia_wall_clock PUBLIC include)
sintonia_strict(sintonia_wall_clock)
sintonia_gtest(text_test unit test/text_test.cc)
target_link_libraries(text_test PRIVATE sintonia_text sintonia_wall_clock)
