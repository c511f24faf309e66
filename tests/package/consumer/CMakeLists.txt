# A project outside Sintonia using the installed VRFT library through find_package(Sintonia)
# (tests/package/consumer_test.sh configures it with CMAKE_PREFIX_PATH=<the install prefix>).
cmake_minimum_required(VERSION 3.25)
project(sintonia_consumer LANGUAGES CXX)
find_package(Sintonia 0.1 REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE Sintonia::vrft)  # the C++20 the headers need comes with it
