# sintonia_json: JSON string literals and numbers for machine output (pure std).
add_library(sintonia_json STATIC json_text.cc)
target_include_directories(sintonia_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
sintonia_strict(sintonia_json)
sintonia_gtest(json_text_test unit json_text_test.cc)
target_link_libraries(json_text_test PRIVATE sintonia_json)
