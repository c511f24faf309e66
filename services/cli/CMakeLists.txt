# `sintonia`, the project's one command: `sintonia X` runs sintonia-X from its own directory,
# where every service builds and installs its commands (SINTONIA_COMMAND_DIR); `sintonia completion
# bash` prints the shell completion script (completion.h).
add_executable(sintonia main.cc)
target_link_libraries(sintonia PRIVATE sintonia_cli_args)
set_target_properties(sintonia PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
sintonia_strict(sintonia)
install(TARGETS sintonia RUNTIME DESTINATION bin)

add_test(NAME sintonia_cli_test COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.py
                                        $<TARGET_FILE:sintonia> ${PROJECT_VERSION})
set_tests_properties(sintonia_cli_test PROPERTIES LABELS unit)
