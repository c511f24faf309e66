# The offline commands `sintonia design` and `sintonia evaluate` (sintonia-design, sintonia-evaluate).
add_library(sintonia_tuner_cli STATIC src/spec.cc src/csv.cc src/commands.cc)
target_include_directories(sintonia_tuner_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sintonia_tuner_cli PUBLIC sintonia_vrft_sim PRIVATE sintonia_json sintonia_text)
sintonia_strict(sintonia_tuner_cli)

foreach(_cmd design evaluate)
  add_executable(sintonia-${_cmd} src/command_main.cc)
  target_link_libraries(sintonia-${_cmd} PRIVATE sintonia_tuner_cli)
  target_compile_definitions(sintonia-${_cmd} PRIVATE SINTONIA_TUNER_CMD="${_cmd}")
  set_target_properties(sintonia-${_cmd} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${SINTONIA_COMMAND_DIR})
  sintonia_strict(sintonia-${_cmd})
  install(TARGETS sintonia-${_cmd} RUNTIME DESTINATION bin)
endforeach()

sintonia_gtest(tuner_cli_test unit test/cli_test.cc)
target_link_libraries(tuner_cli_test PRIVATE sintonia_tuner_cli sintonia_test_support)
target_include_directories(tuner_cli_test PRIVATE ${PROJECT_SOURCE_DIR}/services/tuner/core/test)  # test_util.h
