cmake_minimum_required(VERSION 3.25)
# C is needed: Cyclone's idlc emits .c files holding the type descriptors.
project(sintonia VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# OFF builds only the pure cores (std + Eigen) and their tests: quick to iterate on the algorithms.
option(SINTONIA_WITH_DDS "Build the DDS transport, the daemons and the DDS tests" ON)
# ON (with clang) builds the libFuzzer harnesses of tests/fuzz, and every library with
# AddressSanitizer and UBSan; tests/fuzz/run.sh configures such a build (build-fuzz/).
option(SINTONIA_FUZZ "Build the libFuzzer harnesses (clang; ASan and UBSan everywhere)" OFF)
if(SINTONIA_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SINTONIA_FUZZ needs clang (CMAKE_CXX_COMPILER=clang++), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(-fsanitize=address,undefined,fuzzer-no-link -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Python3 REQUIRED COMPONENTS Interpreter)  # wiregen.py and the purity check
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Protobuf REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 2.1 CONFIG REQUIRED)  # libcli11-dev: every command's and daemon's arguments
if(SINTONIA_WITH_DDS)
  find_package(fastcdr REQUIRED)
  find_package(fastrtps 2.9 REQUIRED)
  find_package(CycloneDDS 0.10 REQUIRED)
endif()

# The user commands (`sintonia` and the `sintonia-X` programs it runs for `sintonia X`) live together.
set(SINTONIA_COMMAND_DIR ${PROJECT_BINARY_DIR}/bin)

enable_testing()
include(GoogleTest)

# Warnings are errors in the project's own code (never in generated code).
function(sintonia_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Werror)
endfunction()

# A unit-test executable of pure logic, discovered by ctest with the label given.
function(sintonia_gtest name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gmock)
  sintonia_strict(${name})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} TIMEOUT 600 DISCOVERY_TIMEOUT 60)
endfunction()

add_subdirectory(idl)
add_subdirectory(services/common)
add_subdirectory(services/cli)
add_subdirectory(services/controller)
add_subdirectory(services/plantsim)
add_subdirectory(services/tuner)
add_subdirectory(services/recorder)
add_subdirectory(tests)
if(SINTONIA_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# What `cmake --install build --prefix P` adds to the programs (each installed beside its target):
# the VRFT design library for other projects (Sintonia::vrft from find_package(Sintonia), or
# pkg-config sintonia), the documents, and the host files and Debian package (deploy/).
install(EXPORT SintoniaTargets NAMESPACE Sintonia:: DESTINATION lib/cmake/Sintonia)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/SintoniaConfig.cmake.in SintoniaConfig.cmake
                              INSTALL_DESTINATION lib/cmake/Sintonia)
# 0.x: a minor version may break the API.
write_basic_package_version_file(SintoniaConfigVersion.cmake COMPATIBILITY SameMinorVersion)
configure_file(cmake/sintonia.pc.in sintonia.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/SintoniaConfig.cmake ${PROJECT_BINARY_DIR}/SintoniaConfigVersion.cmake
        DESTINATION lib/cmake/Sintonia)
install(FILES ${PROJECT_BINARY_DIR}/sintonia.pc DESTINATION lib/pkgconfig)
install(FILES LICENSE README.md BENCHMARKS.md DESTINATION share/doc/sintonia)
install(DIRECTORY docs/ DESTINATION share/doc/sintonia/docs)
add_subdirectory(deploy)
