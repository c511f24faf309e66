# sintonia_json: nlohmann-json, the one way to write (and read) JSON in the project.
add_library(sintonia_json STATIC src/json.cc)
target_include_directories(sintonia_json PUBLIC include)
target_link_libraries(sintonia_json PUBLIC nlohmann_json::nlohmann_json)
sintonia_strict(sintonia_json)
sintonia_gtest(json_test unit test/json_test.cc)
target_link_libraries(json_test PRIVATE sintonia_json)
