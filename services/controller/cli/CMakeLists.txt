# Operator commands `sintonia gains`, `sintonia rollback` and `sintonia mode`: a pure part (argument parsing and
# output formatting over the wire structs) and, with DDS, the commands over the transport.
add_library(sintonia_ops STATIC src/ops.cc)
target_include_directories(sintonia_ops PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sintonia_ops PUBLIC sintonia_wire sintonia_cli_args PRIVATE sintonia_json sintonia_text sintonia_gain_text)
sintonia_strict(sintonia_ops)

sintonia_gtest(ops_test unit test/ops_test.cc)
target_link_libraries(ops_test PRIVATE sintonia_ops sintonia_text)

if(SINTONIA_WITH_DDS)
  add_library(sintonia_ops_commands STATIC src/ops_commands.cc)
  target_link_libraries(sintonia_ops_commands PUBLIC sintonia_ops PRIVATE sintonia_transport sintonia_wall_clock)
  sintonia_strict(sintonia_ops_commands)

  # `sintonia X` execs sintonia-X from its own directory: build them beside the front end.
  foreach(_cmd gains rollback mode)
    add_executable(sintonia-${_cmd} src/${_cmd}_main.cc)
    target_link_libraries(sintonia-${_cmd} PRIVATE sintonia_ops_commands)
    set_target_properties(sintonia-${_cmd} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
    sintonia_strict(sintonia-${_cmd})
  endforeach()
  # Installed beside the front end, which finds them in its own directory.
  install(TARGETS sintonia-gains sintonia-rollback sintonia-mode RUNTIME DESTINATION bin)

  # Over DDS against a real sintonia-controller (and sintonia-plantsim), through the front end.
  sintonia_gtest(ops_e2e_test e2e test/ops_e2e_test.cc)
  target_link_libraries(ops_e2e_test PRIVATE sintonia_test_support sintonia_transport sintonia_ops sintonia_text)
  # The loop tests' process harness (Fleet, GainStateWatch, gain request helpers).
  target_include_directories(ops_e2e_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/e2e/loops)
  target_compile_definitions(ops_e2e_test PRIVATE
    SINTONIA_CLI_BIN="$<TARGET_FILE:sintonia>"
    PLANTSIM_BIN="$<TARGET_FILE:sintonia-plantsim>"
    CONTROLLER_BIN="$<TARGET_FILE:sintonia-controller>"
    PYTHON3_BIN="${Python3_EXECUTABLE}")
  add_dependencies(ops_e2e_test sintonia sintonia-gains sintonia-rollback sintonia-mode sintonia-plantsim sintonia-controller)
endif()
