# sintonia_cli_args: every command's and daemon's argument parsing, on CLI11 (cli_args.h).
add_library(sintonia_cli_args STATIC src/cli_args.cc)
target_include_directories(sintonia_cli_args PUBLIC include)
target_link_libraries(sintonia_cli_args PUBLIC CLI11::CLI11)
target_compile_definitions(sintonia_cli_args PRIVATE SINTONIA_VERSION="${PROJECT_VERSION}")
sintonia_strict(sintonia_cli_args)
sintonia_gtest(cli_args_test unit test/cli_args_test.cc)
target_link_libraries(cli_args_test PRIVATE sintonia_cli_args)
target_compile_definitions(cli_args_test PRIVATE SINTONIA_VERSION="${PROJECT_VERSION}")
