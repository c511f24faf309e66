# sintonia_gain_text: a gain set's names and its name=value text, for every tool that prints one.
add_library(sintonia_gain_text STATIC src/gain_text.cc)
target_include_directories(sintonia_gain_text PUBLIC include)
target_link_libraries(sintonia_gain_text PUBLIC sintonia_wire PRIVATE sintonia_text)
sintonia_strict(sintonia_gain_text)
